vehicle: {mass: 90 mg, body: {height: 14 mm, width: 8 mm, depth: 3 mm}, wing: {chord: 1 nm, taper_start: 0.5 nm, length: 1 nm, alpha: 45 deg}, wing_root: {x: 2 mm, y: 4 mm, z: 0 mm}}
duration: 0.05 s
