mass: 90 mg
body: {height: 14 mm, width: 8 mm, depth: 3 mm}
wing: {chord: 4 mm, taper_start: 3 mm, length: 15 mm, alpha: 45 deg}
wing_root: [2 mm, 4 mm, 0 mm]
