# A long run: 0.6 x 0.54 m of the paper's wall in ten passes (~80 s).
#
# The paper's wall, ground over 0.6 x 0.54 m in ten passes 60 mm apart, ~80 s at the
# paper's 0.1 m/s feed. scripts/long_run.py runs it window by window
# and prints what drifts and what memory does.
task:
  area: {origin: [1.5, -0.3, 1.35], along: [0.0, 0.6, 0.0], across: [0.0, 0.0, -0.54]}
  pass_spacing: 0.06
