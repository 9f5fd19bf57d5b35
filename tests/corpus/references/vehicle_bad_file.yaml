vehicle: ../limits/inertia_triangle.yaml
duration: 0.05 s
