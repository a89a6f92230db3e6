# What the quadruped's ruleset must find, from its size: a stance of 0.90 x 0.45 m, a 9 cm gripper
# with 12 cm fingers, an arm reaching 0.9 m from 0.7 m up, steps up to 0.3 m.
format: wba-rules/scenarios
format_version: 1
scenarios:
  - name: a 1 m2 level floor, more than the stance's 0.405 m2
    primitive: {shape: plane, area: 1.0, normal_z: 1.0, height: 0.0}
    expect: [Support]
  - name: a stair tread of 0.25 m2, 17 cm up (a Step, the kind of Support one paw takes)
    primitive: {shape: plane, area: 0.25, normal_z: 1.0, height: 0.17}
    expect: [Step]
  - name: a stair tread 40 cm up, higher than a step
    primitive: {shape: plane, area: 0.25, normal_z: 1.0, height: 0.4}
    forbid: [Step]
  - name: a table top 0.8 m up, higher than a step and smaller than the stance
    primitive: {shape: plane, area: 0.3, normal_z: 1.0, height: 0.8}
    forbid: [Support, Step]
  - name: a door handle, 1.5 cm in radius and 12 cm long
    primitive: {shape: cylinder, radius: 0.015, length: 0.12, axis_z: 0.0, height: 1.0}
    expect: [Grasp]
    forbid: [Hold]
  - name: a 1.5 cm rail 1 m long
    primitive: {shape: cylinder, radius: 0.015, length: 1.0, axis_z: 0.0, height: 0.8}
    expect: [Hold]
    forbid: [Grasp]
  - name: a 4 cm pole, wider than the gripper closes around
    primitive: {shape: cylinder, radius: 0.04, length: 0.2, axis_z: 1.0, height: 0.6}
    forbid: [Grasp, Hold]
  - name: a box's face, 0.16 m2 and upright
    primitive: {shape: plane, area: 0.16, normal_z: 0.0, height: 0.2}
    expect: [Push]
