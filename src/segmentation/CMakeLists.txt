target_sources(demoseg_core PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/wall_plane.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/classify.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/obstacles.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/feedback.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/propagator.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/result_json.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/single_cloud.cpp
)
