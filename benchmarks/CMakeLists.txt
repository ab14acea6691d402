# Benchmark executables (speed and memory are measured here, never in timed tests).

# Change detection speed (issue 5, item 6).
add_executable(bench_change bench_change.cpp)
target_include_directories(bench_change PRIVATE ${PROJECT_SOURCE_DIR}/tests/change)
target_link_libraries(bench_change PRIVATE demoseg::core octomap octomath)  # OctoMap: reference run
demoseg_set_warnings(bench_change)

# The paper's Table 1 / Fig. 9 (issue 4, item 6): the same code as `demoseg bench`.
add_executable(bench_table1 bench_table1.cpp)
target_link_libraries(bench_table1 PRIVATE demoseg::core)
target_compile_definitions(bench_table1 PRIVATE DEMOSEG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
demoseg_set_warnings(bench_table1)

# The PCL reference pipelines of issue 6 (item 2): per-stage medians and accuracy over data/mockup30.
add_executable(bench_pcl_pipelines bench_pcl_pipelines.cpp)
target_link_libraries(bench_pcl_pipelines PRIVATE demoseg::core)
target_compile_definitions(bench_pcl_pipelines PRIVATE DEMOSEG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
demoseg_set_warnings(bench_pcl_pipelines)

# Low-level arm planning, SBL vs RRTConnect (issue 7, item 5): the same code as `demoseg bench --planning`.
add_executable(bench_planning bench_planning.cpp)
target_link_libraries(bench_planning PRIVATE demoseg::planning demoseg::sim)
demoseg_set_warnings(bench_planning)

# Simulator render speed (issue 3), with the ideal-geometry render as the same-process reference.
add_executable(bench_sim_render bench_sim_render.cpp)
target_link_libraries(bench_sim_render PRIVATE demoseg::sim)
demoseg_set_warnings(bench_sim_render)

# Laser designation (issue 8): tremor sweep, detection and false-spot rates, compositing frames/s.
add_executable(bench_designation bench_designation.cpp)
target_link_libraries(bench_designation PRIVATE demoseg::hri demoseg::sim)
demoseg_set_warnings(bench_designation)

# The tube check's cost (docs/autonomy.md "Relocation"): a consistent pose and a 5 cm slide's search.
add_executable(bench_tube_check bench_tube_check.cpp)
target_link_libraries(bench_tube_check PRIVATE demoseg::autonomy)
demoseg_set_warnings(bench_tube_check)

# The closed loop over 10 seeds of the mock-up (issue 7, item 7): collisions, bricks, progress and push-area
# errors, step times.
add_executable(bench_demolition bench_demolition.cpp)
target_link_libraries(bench_demolition PRIVATE demoseg::autonomy)
demoseg_set_warnings(bench_demolition)

# Soak (issue 11, item 2): 10,000 frames of the looped mock-up sequences through the propagator and the diff;
# resident memory, per-frame thread CPU, lost frames against the ground truth (docs/reliability.md).
add_executable(bench_soak bench_soak.cpp)
target_link_libraries(bench_soak PRIVATE demoseg::core demoseg::sim)
target_compile_definitions(bench_soak PRIVATE DEMOSEG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
demoseg_set_warnings(bench_soak)

# demoseg_node at 30 Hz (issue 10, item 1): segmented/dropped clouds, node CPU and memory, against the same
# node with glibc's default allocator thresholds as the reference.
if(TARGET demoseg_node)
  add_executable(bench_ros_node bench_ros_node.cpp)
  target_link_libraries(bench_ros_node PRIVATE demoseg::ros nlohmann_json::nlohmann_json)
  target_compile_definitions(bench_ros_node PRIVATE DEMOSEG_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                             DEMOSEG_NODE="$<TARGET_FILE:demoseg_node>" DEMOSEG_ROSMASTER="${DEMOSEG_ROSMASTER}")
  demoseg_set_warnings(bench_ros_node)
  add_dependencies(bench_ros_node demoseg_node)
endif()
