/**:
  ros__parameters:
    suspension:
      active_force_limit: 0.0
      mode: active
    estimator:
      noise_std: 5.0e-05
    duration: 10.0
    real_time_factor: 1.0
