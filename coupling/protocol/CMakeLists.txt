# The coupling protocol: FlatBuffers codec, ZeroMQ channel, the two sessions, and the key tool.
add_library(cosim_protocol
  protocol_errors.cpp
  wire_codec.cpp
  ipc_socket_file.cpp
  channel.cpp
  session.cpp)
cosim_target_defaults(cosim_protocol)
target_link_libraries(cosim_protocol
  PUBLIC cosim_coupling_headers cosim_core
  PRIVATE cosim_schemas cosim_zmq)

# coupling_keygen NAME: writes a CURVE key pair NAME.key (secret) and NAME.pub for the scene.
add_executable(coupling_keygen keygen_main.cpp)
cosim_target_defaults(coupling_keygen)
target_link_libraries(coupling_keygen PRIVATE cosim_core cosim_zmq)
