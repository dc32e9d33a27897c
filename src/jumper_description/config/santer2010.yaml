# Design description of Santer's actuated bistable jumping structure.
# M. Santer, "Actuated Bistable Jumping Structures", J. Mech. Des. (2010).
# Units are part of every key name; jumper_description converts everything to SI on load.
# A partial YAML (or `--set key.path=value`) applied on top of this file changes single numbers.
schema_version: 1
name: santer2010

# Sec. 3: spring steel for both tape springs and leaf springs.
material:
  youngs_modulus_GPa: 210.0
  poisson_ratio: 0.3
  density_kg_m3: 7900.0

# Sec. 3: leaf springs (length a). The paper prints EI = 47,000 N mm^2; E*d*t^3/12 gives
# 46,874 N mm^2 (-0.27 %). `bending_stiffness_source` picks which one the models use.
leaf_spring:
  length_mm: 120.0
  thickness_mm: 0.52
  depth_mm: 19.05
  bending_stiffness_Nmm2: 47000.0
  bending_stiffness_source: printed   # printed | derived

# Sec. 3: tape springs (length b). Arc length, radius and angle are printed as given
# (25.4 mm / 12.6 mm is 115.5 deg, not 75 deg: the paper's numbers disagree; only the
# length b and the tape mass enter the models). Thickness is not given: the tape mass is
# what remains of the 70 g after corners and leaves (Sec. 3.5).
tape_spring:
  length_mm: 120.0
  arc_length_mm: 25.4
  radius_mm: 12.6
  subtended_angle_deg: 75.0

# Sec. 3, Fig. 1b, Fig. 4: rigid aluminium corner pieces.
corner:
  alpha_deg: 55.0               # angle between tape and leaf springs
  actuator_offset_L1_mm: 17.0   # F2 attachment point beyond the corner, on the tape line
  foot_length_L2_mm: 25.0       # jumping foot, the tape line extended beyond the corner

# Sec. 3, 3.4, 3.5: 70 g in all, three NiTi springs included; 11.25 g per corner piece in
# the detailed model. The 1-DOF model lumps a quarter of the total at each corner.
mass:
  total_g: 70.0
  corner_piece_g: 11.25

# Sec. 2.1, 3.1, Fig. 1a: moment-rotation law of one tape spring end (per corner), an
# elastic single-valued curve of the corner rotation theta (0 = tape straight).
# Linear rise to the locking moment, a near-vertical drop after the peak, and the
# post-buckled plateau M* from the regained-stiffness angle 5.075 deg on. Calibration:
# the peak angle (2.75 deg) was chosen so that the perfect-transfer energy of Eq. 3
# without actuation, U_eps, is the paper's 0.382 J; see README "Tape spring law".
# Beyond the last point the law stays at its last moment; below 0 it continues the first
# segment's slope.
tape_law:
  lock_moment_Nmm: 650.0
  post_buckled_moment_Nmm: 50.0
  regain_stiffness_deg: 5.075
  rotation_deg: [0.0, 2.75, 2.85, 5.075, 45.0]
  moment_Nmm: [0.0, 650.0, 50.0, 50.0, 50.0]

# Sec. 3.2, Eqs. 1-2, Fig. 3: NiTi tension spring actuators (x = extension from L0, mm).
#   F_hot  = hot_stiffness * x                                        (Eq. 1)
#   F_cold = cold_plateau * (1 - exp(-cold_decay * x)) + cold_stiffness * x   (Eq. 2)
# Three springs in all: F1 between the tape midpoints, one F2 per leaf spring. The half
# model (one leaf, half of each tape, F1 on the symmetry axis) therefore holds ONE F2 spring
# and half of F1; the paper's Eqs. 4, 13, 18 print 2*F2 (set f2_springs_per_half: 2 for that
# literal reading; its jump falls far below the paper's own rows, docs/models.md).
# The thermal time constants are NOT in the paper: assumptions for the full cycle.
actuators:
  unstretched_length_mm: 28.0
  free_stroke_mm: 110.0
  blocked_force_N: 30.0
  hot_stiffness_N_per_mm: 0.296
  cold_plateau_N: 3.419
  cold_decay_per_mm: 0.054
  cold_stiffness_N_per_mm: 0.0072
  f2_springs_per_half: 1
  f1_share_per_half: 0.5
  heating_time_constant_s: 0.5
  cooling_time_constant_s: 3.0

# Sec. 3.4: the dynamic snap starts at rest at this absolute corner rotation, where the
# tape has regained positive stiffness and exerts M*.
snap:
  start_angle_deg: 5.075

# Sec. 3.5: nonlinear dynamic beam model (HHT-alpha, SAMCEF sign convention).
beam_model:
  hht_alpha: 0.1
  leaf_elements: 40

environment:
  gravity_m_s2: 9.81

# Beyond the paper (full actuation cycle): assumptions, not measurements.
full_cycle:
  structural_damping_ratio: 0.02   # modal damping of the structure's vibration after landing
  touchdown_restitution: 0.0       # vertical coefficient of restitution of the feet

# Energy sinks of the physical prototype that the paper names but does not model (Sec. 4.2,
# Conclusion). All OFF by default (the models are lossless during the snap, as the paper's);
# docs/models.md "Losses" derives them and calibrates one at a time on Table 1's physical row.
losses:
  foot_friction_coefficient: 0.0        # Coulomb mu between the feet and the ground
  fold_damping_Nmm_s_per_rad: 0.0       # viscous moment per corner fold, acts all the time
  parasitic_mass_top_corners_g: 0.0     # added at EACH top corner piece
  parasitic_mass_bottom_corners_g: 0.0  # added at EACH bottom corner piece
  parasitic_mass_top_tape_midspan_g: 0.0     # one point mass at the mid-span of the top tape
  parasitic_mass_bottom_tape_midspan_g: 0.0  # one at the mid-span of the bottom tape
  actuator_spring_mass_g: 0.0           # mass of EACH NiTi spring (0: lumped in the corners)
  actuator_spring_end_fraction: 0.5     # share of a spring's mass moving with each end
