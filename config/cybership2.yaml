# CyberShip II 3-DOF manoeuvring model and its full-scale electric drive.
#
# Hydrodynamic and actuator coefficients are MODEL SCALE (the 1.255 m laboratory model),
# from Skjetne, Smogeli & Fossen (2004), "Modeling, Identification, and Adaptive Maneuvering
# of CyberShip II", Modeling, Identification and Control 25(1):3-27 (SPEC §6; four open
# implementations agree on these numbers). NED body axes: x forward, y starboard, z down.
# The simulator Froude-scales them to `scale_lambda` (speed and time x sqrt(lambda), length
# x lambda, force x lambda^3, power x lambda^3.5, torque x lambda^4, rev/s / sqrt(lambda)).
# The DC-motor constants at the end are FULL SCALE (at scale_lambda) and are our choice:
# CyberShip II publishes none. Loaded by usv_sim.params.load_vessel_params; every key is
# required, unknown keys are refused.

# --- Froude scale -------------------------------------------------------------------------
scale_lambda: 70.0        # [-] 1:70 -> an 87.9 m, 20.3 m beam supply ship (SPEC §6)

# --- Rigid body (Skjetne et al. 2004, Table 1) --------------------------------------------
m: 23.8                   # [kg] mass
Iz: 1.76                  # [kg m^2] yaw moment of inertia about CO
xg: 0.046                 # [m] x of the centre of gravity, ahead of CO
length: 1.255             # [m] length overall
beam: 0.29                # [m] beam

# --- Added mass (Skjetne et al. 2004) ------------------------------------------------------
X_udot: -2.0              # [kg]
Y_vdot: -10.0             # [kg]
Y_rdot: 0.0               # [kg m]
N_vdot: 0.0               # [kg m]
N_rdot: -1.0              # [kg m^2]

# --- Damping (Skjetne et al. 2004; D(nu) of SPEC §6) ---------------------------------------
X_u: -0.72253             # [kg/s]          X_u
X_uu: -1.32742            # [kg/m]          X_|u|u
X_uuu: -5.86643           # [kg s/m^2]      X_uuu
Y_v: -0.88965             # [kg/s]          Y_v
Y_vv: -36.47287           # [kg/m]          Y_|v|v
Y_rv: -0.805              # [kg]            Y_|r|v
Y_r: -7.250               # [kg m/s]        Y_r
Y_vr: -0.845              # [kg]            Y_|v|r
Y_rr: -3.450              # [kg m]          Y_|r|r
N_v: 0.03130              # [kg m/s]        N_v
N_vv: 3.95645             # [kg]            N_|v|v
N_rv: 0.130               # [kg m]          N_|r|v
N_r: -1.900               # [kg m^2/s]      N_r
N_vr: 0.080               # [kg m]          N_|v|r
N_rr: -0.750              # [kg m^2]        N_|r|r

# --- Main propellers (Skjetne et al. 2004): T = T_nn |n| n - T_nu |n| u, n in rev/s ---------
T_nn_fwd: 3.65034e-3      # [kg m] T_|n|n+, forward (n > n_bar_u)
T_nu_fwd: 1.52468e-4      # [kg]   T_|n|u+
T_nn_rev: 5.10256e-3      # [kg m] T_|n|n-, reverse (n < n_bar_l)
T_nu_rev: 4.55822e-2      # [kg]   T_|n|u-
prop_x: -0.499            # [m] propeller x (both), Skjetne et al. 2004
prop_y: 0.078             # [m] |y| of each propeller (port at -y, starboard at +y)
prop_diameter: 0.060      # [m] propeller diameter (Lindegaard 2003, PhD thesis, NTNU)
slipstream_ku: 0.5        # [-] induced-velocity factor at the rudder: u_rud = u + ku (u_inf - u)
rho_water: 1014.0         # [kg/m^3] water density in the MC Lab basin (as in Skjetne et al.)
# Shaft torque. CyberShip II publishes no K_Q, so we take Q = (K_Q/K_T) * D * T, i.e. the
# torque-to-thrust ratio of a Wageningen B4-70 propeller at P/D = 1.0 near J = 0.6
# (K_T ~ 0.26, 10 K_Q ~ 0.42 -> K_Q/K_T ~ 0.16). The model's own thrust at 5 m/s full scale
# gives K_T = T/(rho n^2 D^4) = 0.28 at J = u/(nD) = 0.58, consistent with that chart. Open-water
# efficiency eta0 = J/(2 pi K_Q/K_T) is then 0.58 at 5 m/s cruise and 0.50 at top speed.
# J, K_T and K_Q/K_T are Froude invariant, so the same ratio holds at full scale.
kq_over_kt: 0.16          # [-]

# --- Rudders in the slipstream (Skjetne et al. 2004): L = (L_d d - L_dd |d| d) |u_rud| u_rud --
L_d_fwd: 6.43306          # [kg/m] L_delta+,      u_rud >= 0
L_dd_fwd: 5.83594         # [kg/m] L_|delta|delta+
L_d_rev: 3.19573          # [kg/m] L_delta-,      u_rud < 0
L_dd_rev: 2.34356         # [kg/m] L_|delta|delta-
rudder_x: -0.549          # [m] rudder x (both)
rudder_y: 0.078           # [m] |y| of each rudder (behind its propeller)

# --- Bow thruster (Skjetne et al. 2004): T3 = T_bow |n3| n3, to starboard -----------------
T_bow: 1.56822e-4         # [kg m]
bow_x: 0.466              # [m] bow thruster x

# --- Actuator limits, MODEL SCALE ----------------------------------------------------------
n_max: 33.333333333       # [rev/s] 2000 rpm, the model's motor limit; gives 1.009 m/s top speed
n_min: -33.333333333      # [rev/s] reverse limit
n_rate_max: 28.0          # [rev/s^2] 0 -> n_max in 1.2 s model = 10 s full scale (rate / lambda)
delta_max_deg: 35.0       # [deg] rudder limit (Skjetne et al. 2004)
delta_rate_deg_s: 20.0    # [deg/s] = 2.4 deg/s full scale (x 1/sqrt(lambda)); SOLAS II-1/29
                          #   asks 35 deg port to 30 deg stbd in 28 s, i.e. >= 2.3 deg/s
n_bow_max: 33.333333333   # [rev/s] bow thruster limit (both directions)
n_bow_rate_max: 28.0      # [rev/s^2]

# --- Full-scale DC drive, one motor per main propeller (eq. 4-9), at scale_lambda ---------
# Our choice for an 88 m diesel-electric supply ship: at lambda = 70 the model's hull needs
# ~23.5 MW of effective power at its 8.44 m/s (16.4 kn) top speed and ~1.7 MW at 5 m/s; the
# propellers are 4.2 m and turn at most 3.98 rev/s (239 rpm). Each shaft is driven through a
# reduction gear by a medium-voltage machine modelled as an equivalent separately-excited DC
# motor (the paper's eq. 5-7):
#   gear_ratio 5      -> motor at most 1194 rpm (125 rad/s), a usual speed for 6.6 kV machines.
#   Ke = Kt = 50      -> back EMF 6.25 kV at top speed on a 6.6 kV bus; with Ke = Kt in SI the
#                        motor converts Ke*omega*I = Q*omega exactly (no iron/friction loss).
#   Ra = 0.05 ohm     -> at top speed I ~ 3.7 kA, V ~ 6.4 kV and Ra I^2 ~ 0.7 MW per motor,
#                        ~3 % copper loss, typical of multi-MW machines (97-98 % efficiency).
# Resulting electrical load (usv_sim.energy): 0.25 MW stopped, 0.95 MW at 2.5 m/s, 6.8 MW at
# 5 m/s, 30 MW at 7.5 m/s, 48 MW at the 8.44 m/s top speed (shaft 46.7 MW; the model's hull
# is draggy for its size, so the drive is large for an 88 m ship).
#   P_b = 250 kW      -> constant payload/hotel load of the autonomous ship (computers, sensors,
#                        radar, communications, pumps, HVAC); counted once for the vessel.
# Gear losses are neglected (gear efficiency 1): Q_motor = Q_shaft / gear, omega_m = gear omega.
motor_Ra: 0.05            # [ohm] armature resistance
motor_Ke: 50.0            # [V s/rad] back-EMF constant
motor_Kt: 50.0            # [N m/A] torque constant
motor_gear_ratio: 5.0     # [-] motor speed / propeller speed
n_motors: 2               # [-] propulsion motors (one per main propeller)
payload_power_W: 250000.0 # [W] P_b of eq. 4, once for the vessel
