# Change detection and task progress (issue 5): sources of demoseg::core. CGAL is confined to hull_volume.cpp.
target_sources(demoseg_core PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/depth_buffer.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/diff.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/hull_volume.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/instantiate.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/progress.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/sequence.cpp
)
