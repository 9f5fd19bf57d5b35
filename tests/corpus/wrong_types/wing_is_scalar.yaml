mass: 90 mg
body: {height: 14 mm, width: 8 mm, depth: 3 mm}
wing: 4 mm
wing_root: {x: 2 mm, y: 4 mm, z: 0 mm}
