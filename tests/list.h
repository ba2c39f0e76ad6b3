/* tests/list.h - the test registry: every test function, in run order */
#define TESTS(X)                                                                \
  X(test_api_status_and_mode_names) X(test_api_bad_scene_input)                \
  X(test_api_bad_options) X(test_api_bad_trace_input) X(test_api_bad_trace_options) X(test_api_packet_set_ray) \
  X(test_api_invalid_rays) X(test_api_counting_allocator)                      \
  X(test_api_failing_allocator) X(test_api_stats_basics)                       \
  X(test_api_stats_counters) X(test_api_tracer) X(test_api_hit_origin_overflow) \
  X(test_modes_soup) X(test_modes_mixed_scene) X(test_modes_closed_meshes)     \
  X(test_modes_grid_ties) X(test_modes_duplicates) X(test_modes_packet_sizes)  \
  X(test_modes_trace_options) X(test_modes_moller_plain) X(test_modes_plain_box) X(test_modes_axis_planes) \
  X(test_double_soup) X(test_double_closed) X(test_double_far)                 \
  X(test_build_options) X(test_build_one_triangle) X(test_build_equal_centroids) \
  X(test_build_identical_triangles) X(test_build_degenerate)                   \
  X(test_build_get_triangle_normal)          \
  X(test_build_million)                                                        \
  X(test_render_deterministic) X(test_render_seeds_coverage)                   \
  X(test_render_average) X(test_render_invalid_desc) X(test_render_stats)      \
  X(test_offset_origin)                                                        \
  X(test_obj_valid) X(test_obj_errors) X(test_obj_mtl_opacity) X(test_scene_cornell) X(test_scene_atrium) \
  X(test_extremes_scale_translate) X(test_extremes_ray_values)                 \
  X(test_extremes_degenerate_triangles) X(test_extremes_identical_one_empty)   \
  X(test_extremes_packet_shapes) X(test_extremes_float_ends)                                               \
  X(test_accuracy_leaks) X(test_accuracy_self_intersection) X(test_accuracy_fuzz_regressions) \
  X(test_interval_conservative) X(test_interval_mechanisms) \
  X(test_holes_big_floor_self_hits) X(test_holes_t_underflow) X(test_holes_coordinate_range) \
  X(test_holes_render_checks) X(test_holes_stack_64k) X(test_holes_scale_invariance) \
  X(test_counters_one_ray) X(test_counters_packet_alternating) X(test_counters_simd_wide) X(test_counters_pop_cull) X(test_counters_occlusion_order) X(test_counters_alone_done)                 \
  X(test_counters_interval_tests) X(test_counters_degenerate_tree) X(test_decision_thresholds) X(test_decision_exact_intervals) X(test_decision_switch_floor)                 \
  X(test_quality_sah) X(test_quality_counts)                                   \
  X(test_whitebox_box_pad) X(test_whitebox_box_grazing) X(test_whitebox_interval_ulps) X(test_whitebox_sys_alloc) X(test_whitebox_wide_quality) X(test_whitebox_split_pair) X(test_whitebox_blocks) X(test_whitebox_partition_small) X(test_whitebox_refit_maxabs) X(test_whitebox_wide_fill) X(test_whitebox_rays_load) \
  X(test_tail_sizes) X(test_tail_counts) X(test_soundness_cull_slack) \
  X(test_guards_interval_margins) X(test_guards_allhit_face_on_bound) X(test_guards_careful_plain) \
  X(test_guards_sim_counters) X(test_guards_last_bin_split) \
  X(test_core_one_ray_api) X(test_core_fast_exit) X(test_core_modes_branching) X(test_core_wide_validate) \
  X(test_core_block_edges) X(test_core_bad_rays) X(test_core_stack) X(test_core_wide_only) \
  X(test_stream_counts_modes) X(test_stream_caller_order) X(test_stream_bad_input_and_memory) \
  X(test_stream_auto_hybrid) X(test_stream_auto_rule) X(test_stream_stack) \
  X(test_instances_modes_identical) X(test_instances_tie_lower_position) X(test_instances_vs_merged) X(test_instances_translation_exact) \
  X(test_instances_masks) X(test_instances_update) X(test_instances_bad_input) \
  X(test_instances_empty_scene) X(test_instances_hit_origin) X(test_instances_stack) X(test_instances_front_cull_filter) \
  X(test_filter_front_sign) X(test_filter_cull_back) X(test_filter_any_hit) X(test_filter_ties) \
  X(test_refit_matches_build) X(test_refit_degenerate) X(test_refit_errors) X(test_refit_shared)
