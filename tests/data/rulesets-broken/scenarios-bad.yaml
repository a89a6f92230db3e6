format: wba-rules/scenarios
format_version: 1
scenarios:
  - name: a floor with a radius
    primitive: {shape: plane, area: 0.8, normal_z: 1.0, radius: 0.2}
    expect: [Support]
  - name: a rail
    primitive: {shape: cylinder, radius: 0.015, length: 1.0, axis_z: 2.0}
    expect: [Hodl]
  - name: nothing expected
    primitive: {shape: sphere, radius: 0.03}
