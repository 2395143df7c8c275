# Parameter template for your own vehicle: copy it, replace every value marked MEASURE or LOOK UP,
# then `rz check-params my_vehicle.yaml` and `rz vehicle --params my_vehicle.yaml`.
# The values below are the paper's corner (Table 1) and soil (Table 2), so the file is valid as it
# stands, but they describe a 1.4 t corner, not yours. docs/vehicle.md "On your vehicle" says how to get each.
# Units are SI. rcl applies sections in file order: keep /** first, then /<corner>/**.
/**:                                   # every corner
  ros__parameters:
    rate_hz: 1000.0                    # LOOK UP: your travel driver's sample rate [Hz]
    corner:                            # the observer's model (eq 15): these set R_z
      sprung_mass: 1221.7              # MEASURE: m_s [kg], this corner's share of the body (scale, minus m_u)
      unsprung_mass: 180.0             # MEASURE or LOOK UP: m_u [kg], wheel, tire, hub, brake, half the links
      suspension_stiffness: 200000.0   # LOOK UP: K_s [N/m] at the wheel (spring rate x motion ratio^2)
      suspension_damping: 50000.0      # LOOK UP: C_s [N s/m] at the wheel, passive damper (compression and rebound: their mean)
      damping_rebound_ratio: 1.0       # LOOK UP: C_rebound / C_compression of that damper (1 = symmetric)
      tire_stiffness: 397450.0         # LOOK UP: K_t [N/m] at your inflation pressure
      tire_damping: 3974.5             # C_t [N s/m]; about K_t / 100 if unknown
      ground_stiffness: 34667.0        # K_g [N/m] of the ground under the tire, in series with K_t
      ground_damping: 346.67           # C_g [N s/m]
      gravity: 9.81
    suspension:
      mode: passive                    # passive, semi_active or active (then the driver sends F_sd as effort)
    estimator:
      noise_std: 5.0e-05               # MEASURE: sigma_L [m], travel noise at rest (std of a still recording)
      payload_sigma: 0.15              # how far the payload may be from the nominal m_s, 1-sigma, x m_s g
      # The travel's zero is the ride height at rest at the nominal load above (docs/vehicle.md "Payload and the static load").
    # Below: used by the limits only (the monitor), never by the R_z estimate.
    tire:
      diameter: 0.94                   # LOOK UP: D [m], unloaded
      width: 0.32                      # LOOK UP: b [m], section width
    soil:
      name: norfolk_sandy_loam         # the ground you drive on, from the soil library (docs/model.md "Soil library")
    traction:
      steering_fraction: 0.2           # steering limit as a fraction of R_z,s
    peak_friction_default: 0.0         # mu_px without a peak_friction topic; 0 = the soil's Mohr-Coulomb value
# One section per corner, only for what differs from /**: the driver's topic and joint name, a
# corner's own masses (front and rear differ), its own rate.
/fl/**:
  ros__parameters:
    travel_topic: suspension/travel    # LOOK UP: the driver's JointState topic; relative = under /fl
    joint_name: fl_suspension          # LOOK UP: the entry of JointState.name that holds this travel
/fr/**:
  ros__parameters:
    travel_topic: suspension/travel
    joint_name: fr_suspension
/rl/**:
  ros__parameters:
    travel_topic: suspension/travel
    joint_name: rl_suspension
/rr/**:
  ros__parameters:
    travel_topic: suspension/travel
    joint_name: rr_suspension
