vehicle: ../yaml_construct/binary_junk.yaml
duration: 0.05 s
