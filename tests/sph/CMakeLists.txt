# Verification tests of the SPH workpiece solver (label sph): each compares with an independent
# answer (analytic solution, Hooke's law, a separately integrated material point, conservation).
cosim_add_test(NAME sph_kernel_tests LABEL sph
  SOURCES test_kernel.cpp test_johnson_cook.cpp
  LIBRARIES cosim_sph)
cosim_add_test(NAME sph_physics_tests LABEL sph
  SOURCES test_heat_conduction.cpp test_compression.cpp test_elastic_wave.cpp
          test_failures.cpp test_body_force.cpp test_velocity_filter.cpp
          test_bounded_heat.cpp
  LIBRARIES cosim_sph)
# The rubber rings are also one of the hard cases (docs/stability.md; tests/stability runs this
# binary under label stability).
cosim_add_test(NAME sph_rings_tests LABEL sph
  SOURCES test_rings.cpp
  LIBRARIES cosim_sph)
cosim_add_test(NAME sph_backend_tests LABEL sph
  SOURCES test_backends.cpp
  LIBRARIES cosim_sph)
