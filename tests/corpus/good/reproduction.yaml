name: c0001_x-0.4
case_seeds: [123456789]
base: {steps: docking, start: {x: -0.4, y: 0.3}}
