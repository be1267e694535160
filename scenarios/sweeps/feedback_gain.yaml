# The controller's feedback gain lambda (eq. 12), Latin-hypercube samples over [5, 20] 1/s.
name: feedback_gain
base: ../abduction_6dof.yaml
axes:
  - {parameter: controller.gain_lambda, bounds: [5.0, 20.0]}
sampling: {kind: latin-hypercube, samples: 6, seed: 1}
metrics:
  - report
  - {channel: controller.tracking_error, stat: max}
  - {channel: arm.hht_superior, stat: at, x: arm.thoracohumeral_elevation, value: 90,
     name: hht_superior_at_90}
