/**:
  ros__parameters:
    suspension:
      mode: passive
    estimator:
      noise_std: 5.0e-05
    duration: 10.0
    real_time_factor: 1.0
    lockstep:
      enabled: true
      consumers:
      - /vehicle/observer
      - /vehicle/monitor
      - /recorder
    publish_clock: true
    use_sim_time: true
/recorder:
  ros__parameters:
    lockstep:
      upstream:
      - /clock
      - /vehicle/observer/progress
      - /vehicle/monitor/progress
