# FlatBuffers schemas; the generated headers are produced at build time into the build tree
# (never committed). Targets that use them link foos_schemas.
file(GLOB FOOS_SCHEMAS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.fbs)
set(FOOS_SCHEMA_OUT ${CMAKE_CURRENT_BINARY_DIR}/generated)
set(FOOS_SCHEMA_HEADERS "")
foreach(fbs ${FOOS_SCHEMAS})
  get_filename_component(stem ${fbs} NAME_WE)
  set(hdr ${FOOS_SCHEMA_OUT}/schemas/${stem}_generated.h)
  add_custom_command(OUTPUT ${hdr}
    COMMAND flatbuffers::flatc --cpp --scoped-enums -o ${FOOS_SCHEMA_OUT}/schemas ${fbs}
    DEPENDS ${fbs} flatbuffers::flatc
    COMMENT "flatc ${stem}.fbs")
  list(APPEND FOOS_SCHEMA_HEADERS ${hdr})
endforeach()
add_custom_target(foos_schemas_gen DEPENDS ${FOOS_SCHEMA_HEADERS})
add_library(foos_schemas INTERFACE)
add_dependencies(foos_schemas foos_schemas_gen)
target_include_directories(foos_schemas INTERFACE ${FOOS_SCHEMA_OUT})
target_link_libraries(foos_schemas INTERFACE flatbuffers::flatbuffers)
