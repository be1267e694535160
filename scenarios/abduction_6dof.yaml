# The paper's run (Sarshari et al. 2017, §2.4): 150 deg scapular-plane abduction in 7.2 s,
# 6-DOF glenohumeral joint: the arm, the deformable cartilage contact (eq. 5) and the muscle
# controller (eqs. 9-13) as three FMUs (DESIGN §1).
#
# Values the paper does not give (docs/parameters.md):
#   aggregate_modulus 2.0 MPa  - DESIGN §7: 660 N at 31 % strain on this geometry needs
#                                ~2.0 MPa (the paper's 1.15 MPa peak would need ~3.1 MPa);
#                                within the 2-4 MPa plausibility range of data SOURCES §5
#   damping_coefficient 5 MPa s/m - DESIGN §7: stable closed loop without a rate filter;
#                                ~critical damping 2 sqrt(k m) over the loaded area (§5)
#   gain_lambda 10 1/s         - DESIGN §7 (lambda = 20 chattered with light damping)
#   surface_resolution 6 rings - 1e-9 relative quadrature error (docs/architecture.md §4)
#   rate_filter_time_constant 50 ms - low-pass on the rates in the eq. 12 feedback. The rest
#                                rattle of the head is driven by this feedback (with lambda
#                                -> 0 it vanishes): head accelerations rotate the arm through
#                                the inertial coupling m rho, the rate feedback answers with
#                                muscle forces ~ M11 2 lambda / (2 cm moment arm) that exceed
#                                the shell's tangential stiffness |F| / (r_g - r_h) at the
#                                head's 25-90 Hz. The hanging arm loads the joint lightly
#                                (65 N): with DESIGN §7's 10 ms the head bounces at 56 mm/s,
#                                with 30 ms it rests but c = 2 MPa s/m, r_g - r_h = 3 mm or
#                                s = 3 MPa rattle on at 60-80 mm/s; 50 ms settles them
#                                (lambda = 20 still rattles, 35 mm/s). Tracking poles
#                                -4.7 and -7.7 +- 19j 1/s
#   min_activation 0.01        - resting muscle tone, f_min = 1 % f_max in eq. 13 (OpenSim's
#                                Thelen 2003 / Millard 2012 muscles default to a minimum
#                                activation of 0.01); ~120 N on the joint at rest
#   axial_rotation_per_elevation -0.2 - external GH rotation of 30 deg at 150 deg elevation
#                                (in vivo: 27 +- 11 deg maximal external rotation in lateral
#                                elevation, Acta Orthop 2009, doi:10.3109/17453670903171867);
#                                with axial rotation held at 0 the adductors co-contract above
#                                120 deg (DESIGN §7) and the force peaks at 143 deg
#   arm integrator 1 (Rosenbrock 2(3) W-method, MATLAB's ode23s), tolerances 3e-3 / 3e-5
#                              - the paper's RKF45 (integrator 0) is held by stability on
#                                the head's stiff normal mode on the cartilage (eigenvalue
#                                ~ -1.7e3 1/s): 0.95 sub-steps per ms whatever the
#                                tolerance. The W-method uses the contact's K and D
#                                (interface Jacobians) implicitly, so accuracy sets its
#                                step: 0.47 sub-steps per ms. Against the monolithic
#                                reference (HHT mm / force relative, every sample, at fixed
#                                2.5-ms steps):
#                                  tolerances            whole run         test motion
#                                  RKF45 1e-4 / 1e-6     4.2e-5 / 7.8e-5   1.7e-4 / 1.0e-3
#                                  W 1e-3 / 1e-5 (0.66)  7.0e-5 / 4.3e-4   2.0e-4 / 1.1e-3
#                                  W 3e-3 / 3e-5 (0.47)  7.0e-5 / 7.4e-4   5.8e-4 / 1.2e-3
#                                  W 1e-2 / 1e-4 (0.40)  7.0e-5 / 9.2e-4   1.1e-3 / 3.0e-3
#                                (test motion: 60 deg in 2 s, tests/test_paper.py)
#   step control               - variable steps (error indicator + PI, rejected steps rolled
#                                back) on the head position (HHT) and the contact force, the
#                                quantities the paper reports and the arm's coupling to the
#                                contact; tolerances 1e-2 of their nominal values (10 um,
#                                1 N) and relative. The controller samples every 5 ms
#                                (step_multiple 2 x step) and the steps end on its instants.
#                                Over the run the indicator stays below 1: every step is one
#                                5-ms sample (1540 steps); at 3e-3 it cuts them (4153 steps,
#                                271 rejected) with the same result at the sample instants.
#                                Against the monolithic reference at the sample instants:
#                                HHT 6.4e-5 mm, force 1.2e-4 (fixed 2.5-ms steps: 7.0e-5,
#                                7.4e-4). Watching every connected output instead, the head
#                                velocity's ZOH change (its fast normal mode, which the
#                                contact and the sampled controller do not see as a coupling
#                                error) holds the steps to 0.8 ms: 9519 steps, 23 s
#   initial_hht (-0.068, 0.506, -0.219) mm - the head's resting place: where it settles
#                                from the seated position under tone and gravity (12 s of
#                                rest; a ~1 Hz sliding mode on the shell decays over ~5 s).
#                                For other radii or cartilage the 0.5-s rest settles the head
#                                only partly (or start seated: --set arm.initial_hht_y=0 ...)
#   elevation_plane 0 (default) - the arm is elevated in the thorax's scapular plane, the
#                                vertical plane 28.5 deg anterior of the frontal plane, and
#                                hangs vertically at rest (the arm's default initial angles);
#                                1 = about the data set's tilted scapular-plane normal
#                                (docs/results.md, sensitivity)
#   motion_start_time 0.5 s    - the arm rests 0.5 s before the paper's 7.2-s motion
name: abduction_6dof
# The motion: the motion instance's parameters, which the controller and the arm follow
# through their inputs (--set parameters.final_elevation_deg=90 changes it for both).
parameters: {final_elevation_deg: 150.0, motion_duration: 7.2, motion_start_time: 0.5}
# One quantity in every instance that has it: a run whose instances disagree is refused.
shared_parameters: [humeral_head_radius, glenoid_radius, arm_mass, center_of_mass_distance,
                    inertia_xx, inertia_yy, inertia_zz, gravity]
components:
  - name: motion
    fmu: MotionProfile
    role: motion
    parameters: {axial_rotation_per_elevation: -0.2}
  - name: controller
    fmu: MuscleController
    role: controller
    parameters: {gain_lambda: 10.0, min_activation: 0.01, rate_filter_time_constant: 0.05}
    step_multiple: 2
  - name: arm
    fmu: ArmDynamics
    role: arm
    parameters: {max_substep: 0.0025, load_2_point_from_inputs: true,
                 integrator: 1, relative_tolerance: 3.0e-3, absolute_tolerance: 3.0e-5,
                 initial_hht_x: -0.068e-3, initial_hht_y: 0.506e-3, initial_hht_z: -0.219e-3}
  - name: contact
    fmu: CartilageContact
    role: contact
    # Physics faults stop the run naming the cause and the time: the head leaving the fossa,
    # or a peak strain above max_strain (1 = the cartilage crushed through; this run peaks at
    # 0.23). Relax them on purpose: --set contact.fault_on_overcompression=false etc.
    parameters: {aggregate_modulus: 2.0e6, damping_coefficient: 5.0e6, surface_resolution: 6,
                 max_strain: 1.0, fault_on_overcompression: true, fault_on_leaving_fossa: true}
connections:
  - arm.head_position_{x,y,z} -> contact.head_position_{x,y,z}
  - arm.head_velocity_{x,y,z} -> contact.head_velocity_{x,y,z}
  - arm.humerus_angular_velocity_{x,y,z} -> contact.humerus_angular_velocity_{x,y,z}
  - contact.contact_force_{x,y,z} -> arm.load_2_force_{x,y,z}
  - contact.contact_moment_{x,y,z} -> arm.load_2_moment_{x,y,z}
  - contact.contact_stiffness_{x,y,z}{x,y,z} -> arm.load_2_stiffness_{x,y,z}{x,y,z}
  - contact.contact_damping_{x,y,z}{x,y,z} -> arm.load_2_damping_{x,y,z}{x,y,z}
  - contact.linearization_head_{position,velocity}_{x,y,z} -> arm.load_2_head_{position,velocity}_{x,y,z}
  - controller.muscle_force_{x,y,z} -> arm.load_1_force_{x,y,z}
  - controller.muscle_moment_{x,y,z} -> arm.load_1_moment_{x,y,z}
  - arm.gh_angle_{1,2,3} -> controller.gh_angle_{1,2,3}
  - arm.gh_angle_rate_{1,2,3} -> controller.gh_angle_rate_{1,2,3}
  - arm.head_position_{x,y,z} -> controller.head_position_{x,y,z}
  - arm.head_velocity_{x,y,z} -> controller.head_velocity_{x,y,z}
  - contact.contact_force_{x,y,z} -> controller.contact_force_{x,y,z}
  - contact.contact_moment_{x,y,z} -> controller.contact_moment_{x,y,z}
  - motion.desired_gh_angle{,_rate,_acceleration}_{1,2,3} -> controller.desired_gh_angle{,_rate,_acceleration}_{1,2,3}
  - motion.scapula_upward_rotation{,_rate,_acceleration} -> controller.scapula_upward_rotation{,_rate,_acceleration}
  - motion.scapula_upward_rotation{,_rate,_acceleration,_jerk,_snap,_crackle,_pop} -> arm.scapula_upward_rotation{,_rate,_acceleration,_jerk,_snap,_crackle,_pop}
experiment:
  stop_time: 7.7
  algorithm: variable
  step: 0.0025
  max_step: 0.005
  relative_tolerance: 1.0e-2
  absolute_tolerance: 1.0e-2
  watch: [arm.head_position_*, contact.contact_force_*]
logging:
  output: ../logs/abduction_6dof.mcap
  scene: shoulder
  scene_interval: 0.02
