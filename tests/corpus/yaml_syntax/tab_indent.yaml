wing:
	chord: 4 mm
