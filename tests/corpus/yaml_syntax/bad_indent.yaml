mass: 90 mg
  body: 3
