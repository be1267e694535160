# Sensitivity of the paper's numbers to the cartilage: aggregate modulus x damping.
# (docs/results.md; each point is a full 7.2 s run, ~1 min.)
name: cartilage
base: ../abduction_6dof.yaml
axes:
  - {parameter: contact.aggregate_modulus, values: [1.5e6, 2.0e6, 3.0e6]}
  - {parameter: contact.damping_coefficient, values: [2.0e6, 5.0e6, 1.0e7]}
metrics: [report]
keep_logs: false
