# DDS types (idlc, C, keeping type information) and protobuf schemas.
idlc_generate(TARGET lift_idl FILES ${CMAKE_CURRENT_SOURCE_DIR}/lift.idl
              WARNINGS no-implicit-extensibility)
add_library(lift_msgs STATIC)
add_library(lift::msgs ALIAS lift_msgs)
lift_register_target(lift_msgs)
target_link_libraries(lift_msgs PRIVATE lift_idl PUBLIC CycloneDDS::ddsc)
target_include_directories(lift_msgs PUBLIC ${CMAKE_CURRENT_BINARY_DIR})

# Every *.proto here is compiled into one library (each component owns its
# own *_config.proto; run_config.proto composes them).
file(GLOB LIFT_PROTOS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.proto)
add_library(lift_proto STATIC ${LIFT_PROTOS})
add_library(lift::proto ALIAS lift_proto)
lift_register_target(lift_proto)
protobuf_generate(TARGET lift_proto LANGUAGE cpp
                  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
                  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})
target_include_directories(lift_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(lift_proto PUBLIC protobuf::libprotobuf)
