# fsrl_h5: the internal HDF5 helpers (fsrl/h5/h5.h), linked privately into the runtime and the
# trainer's run layer, hidden in both; not installed. Their one lock lives in the runtime
# (runtime/src/h5_lock.cc), so that every user of libhdf5 in a process shares it.
add_library(fsrl_h5 STATIC src/h5.cc)
set_target_properties(fsrl_h5 PROPERTIES POSITION_INDEPENDENT_CODE ON CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)
target_include_directories(fsrl_h5 PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  ${PROJECT_SOURCE_DIR}/runtime/include)
target_include_directories(fsrl_h5 SYSTEM PUBLIC ${HDF5_INCLUDE_DIRS})
target_compile_definitions(fsrl_h5 PUBLIC ${HDF5_DEFINITIONS})
target_link_libraries(fsrl_h5 PUBLIC ${HDF5_C_LIBRARIES} PRIVATE fsrl_warnings)
target_compile_features(fsrl_h5 PUBLIC cxx_std_20)
