# Example programs, built against the in-tree targets. examples/consumer is a separate, external project
# (configured by a test against an installed demoseg) and is not added here.
add_executable(read_dataset read_dataset.cpp)
target_link_libraries(read_dataset PRIVATE demoseg::core)
demoseg_set_warnings(read_dataset)

# Change detection (issue 5): diff two frames, print area, volumes and progress.
add_executable(measure_demolition measure_demolition.cpp)
target_link_libraries(measure_demolition PRIVATE demoseg::core)
demoseg_set_warnings(measure_demolition)

add_executable(segment_sequence segment_sequence.cpp)
target_link_libraries(segment_sequence PRIVATE demoseg::core)
demoseg_set_warnings(segment_sequence)
