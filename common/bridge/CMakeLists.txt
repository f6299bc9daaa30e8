# lift_bridge: the environment bridge client (docs/bridge.md): K environments
# in another process (MineDojo, the test environment of tests/bridge/) as
# lift::world::Environments, over msgs/bridge.proto.
lift_add_library(NAME lift_bridge
  SOURCES src/transport.cc src/bridge.cc
  DEPS lift::common lift::proto lift::world)

# The Python side's message module (<build>/python/bridge_pb2.py), for the
# test environment and tools/bridge/minedojo_bridge.py; protoc of the same
# release as Debian's python3-protobuf (3.21).
set(LIFT_BRIDGE_PY ${CMAKE_BINARY_DIR}/python/bridge_pb2.py)
add_custom_command(OUTPUT ${LIFT_BRIDGE_PY}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_BINARY_DIR}/python
  COMMAND protobuf::protoc --python_out=${CMAKE_BINARY_DIR}/python -I ${PROJECT_SOURCE_DIR}/msgs
          ${PROJECT_SOURCE_DIR}/msgs/bridge.proto
  DEPENDS ${PROJECT_SOURCE_DIR}/msgs/bridge.proto
  COMMENT "bridge_pb2.py for the Python side of the environment bridge")
add_custom_target(lift_bridge_python ALL DEPENDS ${LIFT_BRIDGE_PY})
