90 mg
