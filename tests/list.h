/* tests/list.h - the test registry: every test function, in run order */
#define TESTS(X)                                                                \
  X(test_modes_soup) X(test_modes_mixed_scene) X(test_modes_closed_meshes)     \
  X(test_modes_grid_ties) X(test_modes_duplicates) X(test_modes_packet_sizes)  \
  X(test_modes_trace_options) X(test_modes_moller_plain) X(test_modes_axis_planes)
