# Forward flexion to 120 deg of thoracohumeral elevation in the sagittal plane (plane of
# elevation 90 deg), 4 s after 0.5 s of rest, then held 0.5 s; the GH axial rotation follows
# the paper's -0.2 x HT (the table has no axial column).
# The motion comes from a table, scenarios/motions/flexion_sagittal_100hz.sto: a SYNTHETIC
# minimum-jerk profile sampled at 100 Hz (scenarios/motions/make_motions.py), not measured
# kinematics.
# Everything else is the paper's run, abduction_6dof.yaml, whose comments give the reasons
# for the values. Results: docs/results.md (motions beyond the paper's abduction).
name: flexion_sagittal
# One quantity in every instance that has it: a run whose instances disagree is refused.
shared_parameters: [humeral_head_radius, glenoid_radius, arm_mass, center_of_mass_distance,
                    inertia_xx, inertia_yy, inertia_zz, gravity]
components:
  - name: motion
    fmu: MotionProfile
    role: motion
    # source 1: the table. Cutoff 0: the synthetic table is noise-free, so the quintic
    # spline through its samples alone (a measured one needs the low-pass,
    # docs/motion_profile.md)
    parameters: {source: 1, table_file: motions/flexion_sagittal_100hz.sto,
                 table_cutoff_frequency: 0.0, axial_rotation_per_elevation: -0.2}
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
    # Physics faults as abduction_6dof.yaml: the head leaving the fossa, a peak strain above
    # max_strain; relax them on purpose with --set contact.fault_on_overcompression=false etc.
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
  stop_time: 5.0
  algorithm: variable
  step: 0.0025
  max_step: 0.005
  relative_tolerance: 1.0e-2
  absolute_tolerance: 1.0e-2
  watch: [arm.head_position_*, contact.contact_force_*]
logging:
  output: ../logs/flexion_sagittal.mcap
  scene: shoulder
  scene_interval: 0.02
