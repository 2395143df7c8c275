# The paper's defaults: Table 1 corner, passive damping, Norfolk sandy loam (Table 2), 40 km/h.
# Every node reads the parameters it declares and ignores the rest.
/**:
  ros__parameters:
    rate_hz: 1000.0
    speed: 11.111111111111111   # 40 km/h [m/s]
    suspension:
      mode: passive
    soil:
      name: norfolk_sandy_loam
    terrain:
      terrain_class: E
      seed: 0
    sensor:
      noise_std: 5.0e-05        # sigma_L [m]
