name: "paper
mass: 90 mg
