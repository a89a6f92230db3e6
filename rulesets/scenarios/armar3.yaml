# What ARMAR-III's ruleset (armar3.yaml) must find, from the robot's size: its platform is 0.60 x 0.40 m,
# its hand spans 0.20 m, its arms reach 0.75 m and lift 3 kg. Check with:
#   wba rules check rulesets/armar3.yaml --scenarios rulesets/scenarios/armar3.yaml
format: wba-rules/scenarios
format_version: 1
scenarios:
  - name: a 0.8 m2 level floor (more than the platform's 0.24 m2)
    primitive: {shape: plane, area: 0.8, normal_z: 1.0, height: 0.0}
    expect: [Support]
    forbid: [Grasp, Push]
  - name: a floor tilted by 45 degrees
    primitive: {shape: plane, area: 2.0, normal_z: 0.707, height: 0.0}
    forbid: [Support]
  - name: a 2 m2 wall
    primitive: {shape: plane, area: 2.0, normal_z: 0.0, height: 1.0}
    expect: [Lean]
    forbid: [Support, Push]
  - name: a chair's back, 0.2 m2 and upright
    primitive: {shape: plane, area: 0.2, normal_z: 0.05, height: 0.7}
    expect: [Push]
    forbid: [Support]
  - name: a 3 cm rail 1 m long (a handrail)
    primitive: {shape: cylinder, radius: 0.015, length: 1.0, axis_z: 0.0, height: 0.9}
    expect: [Hold]
    forbid: [Grasp]
  - name: a 2 cm handle 15 cm long
    primitive: {shape: cylinder, radius: 0.02, length: 0.15, axis_z: 1.0, height: 1.0}
    expect: [Grasp]
    forbid: [Hold]
  - name: a 5 cm pipe 0.7 m long, as in the paper's experiment
    primitive: {shape: cylinder, radius: 0.05, length: 0.7, axis_z: 1.0, height: 0.35}
    expect: [Lift]
  - name: a 20 cm bin, thicker than the hand closes around
    primitive: {shape: cylinder, radius: 0.2, length: 0.5, axis_z: 1.0, height: 0.25}
    forbid: [Grasp, Hold]
  - name: a 3 cm ball
    primitive: {shape: sphere, radius: 0.03, height: 0.8}
    expect: [Grasp, Lift]
  - name: a 1 m ball, more than both arms close around
    primitive: {shape: sphere, radius: 1.0, height: 1.0}
    forbid: [Grasp, Lift]
