mass: 90 mg
wing:
  chord: 4 mm
	taper_start: 3 mm
