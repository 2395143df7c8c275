/**:
  ros__parameters:
    suspension:
      mode: passive
    estimator:
      noise_std: 5.0e-05
    duration: 10.0
    real_time_factor: 1.0
