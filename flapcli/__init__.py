"""flapcli: design studies of flapping-wing MAVs with biased split-cycle wingbeats.

SI units everywhere inside the package; any other unit is spelled in the name
(``stroke_amplitude_deg``). Floors import only downward::

    vehicle, geometry, kinematics        (parameters, planform, forcing functions)
    aero/                                 (coefficients, quasi-steady and truth kernels)
    averaging                             (cycle averages, control derivatives)
    dynamics, control/, analysis          (6-DOF, allocation and controllers, rank)
    sim, sweep                            (flight loop, design studies)
    config, report/, cli                  (files, outputs, commands)
"""

__version__ = "0.1.0"
