# A 7-joint series-elastic arm of the KUKA LBR iiwa 7 R800 class: the LBR's kinematics and mass
# distribution (lbr_sea7.urdf) with a series-elastic actuator in every joint. It is a realistic
# model of such an arm, not an identification of a particular one. Where each figure comes from
# (published, or "chosen" with the reason): docs/robot-parameters.md, "The 7-joint arm (lbr_sea7)".
# In short:
#   torque and speed per joint: KUKA's LBR iiwa 7 R800 specification (max. torque 176, 176, 110,
#     110, 110, 40, 40 N m; max. speed 98, 98, 100, 130, 140, 180, 180 deg/s);
#   V_m: chosen: the stall torque at V_max is 1.5x the joint's max. torque (V_m = 1.5 tau_max/V_max);
#   d_m: chosen: the no-load speed at V_max is 1.3x the joint's max. speed (d_m = V_m V_max/w0);
#   J_m: chosen: a motor mechanical time constant J_m/d_m of 6 ms (BLDC motor plus harmonic
#     drive; the CompAct arm's calibrated motors have 5.9 ms);
#   k_s: chosen: the spring deflects 0.1 rad at the joint's max. torque (k_s = tau_max / 0.1 rad);
#   d_s: chosen: 2 % of critical damping of the spring against the motor, 2 * 0.02 sqrt(k_s J_m);
#   gear_ratio 160: chosen, the harmonic-drive ratio of arms of this class;
#   voltage_limit 48 V: chosen, a 48 V DC bus (this class's supply; the CompAct arm has 24 V).
# All actuator values are on the link side of the gearbox (paper eqs. 2-3):
#   J_m th'' + d_m th' = V_m u - tau,   tau = k_s (th - q) + d_s (th' - q')
robot: lbr_sea7
urdf: lbr_sea7.urdf             # relative to this file
sample_period_s: 0.001          # T
gravity: [0.0, 0.0, -9.81]      # m/s^2, base frame

joints:                         # in chain order, names as in the URDF
  - name: j1                    # A1 base roll: 176 N m, 98 deg/s
    k_s: 1760.0                 # spring stiffness (N m/rad)
    d_s: 1.4163                 # spring damping (N m s/rad)
    J_m: 0.71237                # reflected motor inertia (kg m^2)
    d_m: 118.7291               # reflected motor damping incl. back-EMF (N m s/rad)
    V_m: 5.5                    # voltage-to-torque gain (N m/V)
    gear_ratio: 160.0           # N
    voltage_limit: 48.0         # V_max (V)
  - name: j2                    # A2 shoulder pitch: 176 N m, 98 deg/s
    k_s: 1760.0
    d_s: 1.4163
    J_m: 0.71237
    d_m: 118.7291
    V_m: 5.5
    gear_ratio: 160.0
    voltage_limit: 48.0
  - name: j3                    # A3 upper-arm roll: 110 N m, 100 deg/s
    k_s: 1100.0
    d_s: 0.8763
    J_m: 0.43633
    d_m: 72.7216
    V_m: 3.4375
    gear_ratio: 160.0
    voltage_limit: 48.0
  - name: j4                    # A4 elbow pitch: 110 N m, 130 deg/s
    k_s: 1100.0
    d_s: 0.7686
    J_m: 0.33564
    d_m: 55.9397
    V_m: 3.4375
    gear_ratio: 160.0
    voltage_limit: 48.0
  - name: j5                    # A5 forearm roll: 110 N m, 140 deg/s
    k_s: 1100.0
    d_s: 0.7406
    J_m: 0.31166
    d_m: 51.944
    V_m: 3.4375
    gear_ratio: 160.0
    voltage_limit: 48.0
  - name: j6                    # A6 wrist pitch: 40 N m, 180 deg/s
    k_s: 400.0
    d_s: 0.2375
    J_m: 0.08815
    d_m: 14.6912
    V_m: 1.25
    gear_ratio: 160.0
    voltage_limit: 48.0
  - name: j7                    # A7 flange roll: 40 N m, 180 deg/s
    k_s: 400.0
    d_s: 0.2375
    J_m: 0.08815
    d_m: 14.6912
    V_m: 1.25
    gear_ratio: 160.0
    voltage_limit: 48.0

sensors:                        # chosen: the CompAct arm's sensors (paper section IV-A), so that
  link_encoder:                 # the two arms' runs compare
    bits: 12
    ideal: false
  motor_encoder:
    bits: 12
    placement: before_gearbox
    ideal: false
  velocity_filter:
    type: butterworth_differentiator
    order: 3
    cutoff_hz: 20.0
    ideal: false

# Design weights (paper section IV-B's form; every key optional, lists per joint in original
# state order). Chosen: the paper's weights for every joint (its 10 x Q1 on the link position
# without the 0.1 it gives the CompAct's joint 4), and r = 1 on every joint, i.e. the paper's
# r = 2-4 per V^2 on a 24 V drive scaled by (24/48)^2 to the same cost per fraction of V_max,
# rounded up.
design:
  q_link_position: [10, 10, 10, 10, 10, 10, 10]
  q_link_velocity: [0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1]
  q_motor_position: [10, 10, 10, 10, 10, 10, 10]
  q_motor_velocity: [0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1]
  q_integrator: [0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5]
  r: [1, 1, 1, 1, 1, 1, 1]                 # 1/V^2
  beta: 0.01                               # noise variance of eq. (12)
  delta: 0.99999                           # LMI disc radius of eq. (14)
  integrator_on: motor_position            # the paper's eq. 5
