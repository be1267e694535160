# The paper's comparator (§2.4): the same abduction with a 3-DOF ball-and-socket joint
# (head centre held seated) and the stability constraint in the load sharing: the joint
# reaction must point into the glenoid within the rim (EPFL VHP cone, 11.9 x 15.6 mm).
# The contact force of this model is the joint reaction (arm.joint_reaction_force_*).
# Muscle tone, rate filter, axial-rotation profile and rest period as abduction_6dof.yaml.
name: abduction_3dof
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
    parameters: {gain_lambda: 10.0, min_activation: 0.01, rate_filter_time_constant: 0.05,
                 stability_constraint: true}
    step_multiple: 5
  - name: arm
    fmu: ArmDynamics
    role: arm
    parameters: {translations_locked: true, max_substep: 0.005}
connections:
  - controller.muscle_force_{x,y,z} -> arm.load_1_force_{x,y,z}
  - controller.muscle_moment_{x,y,z} -> arm.load_1_moment_{x,y,z}
  - arm.gh_angle_{1,2,3} -> controller.gh_angle_{1,2,3}
  - arm.gh_angle_rate_{1,2,3} -> controller.gh_angle_rate_{1,2,3}
  - arm.head_position_{x,y,z} -> controller.head_position_{x,y,z}
  - arm.head_velocity_{x,y,z} -> controller.head_velocity_{x,y,z}
  - motion.desired_gh_angle{,_rate,_acceleration}_{1,2,3} -> controller.desired_gh_angle{,_rate,_acceleration}_{1,2,3}
  - motion.scapula_upward_rotation{,_rate,_acceleration} -> controller.scapula_upward_rotation{,_rate,_acceleration}
  - motion.scapula_upward_rotation{,_rate,_acceleration,_jerk,_snap,_crackle,_pop} -> arm.scapula_upward_rotation{,_rate,_acceleration,_jerk,_snap,_crackle,_pop}
experiment:
  stop_time: 7.7
  algorithm: fixed
  step: 0.005
logging:
  output: ../logs/abduction_3dof.mcap
