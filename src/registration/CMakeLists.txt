target_sources(demoseg_core PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/preprocess.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/factory.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/simple_aligners.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/projective_icp.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/pcl_icp.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/sac_ia_narf.cpp
)
# GCC 12 reports -Warray-bounds false positives inside Eigen's Umeyama (instantiated by PCL's registration
# templates), not in our code.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/pcl_icp.cpp ${CMAKE_CURRENT_SOURCE_DIR}/sac_ia_narf.cpp
                            PROPERTIES COMPILE_OPTIONS "-Wno-array-bounds")
