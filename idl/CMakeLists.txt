# Wire and config schemas. Protobuf messages (config, later tensor bundles) build into one
# static library, included as "idl/<name>.pb.h"; DDS IDL types join when the data plane lands.
set(SOCNAV_PROTOS config.proto tensor_bundle.proto tensorboard.proto)

set(generated)
foreach(proto ${SOCNAV_PROTOS})
  get_filename_component(stem ${proto} NAME_WE)
  set(out_h ${PROJECT_BINARY_DIR}/idl/${stem}.pb.h)
  set(out_cc ${PROJECT_BINARY_DIR}/idl/${stem}.pb.cc)
  add_custom_command(
    OUTPUT ${out_h} ${out_cc}
    COMMAND protobuf::protoc --cpp_out=${PROJECT_BINARY_DIR} -I ${PROJECT_SOURCE_DIR}
            ${PROJECT_SOURCE_DIR}/idl/${proto}
    DEPENDS ${proto} protobuf::protoc
    COMMENT "protoc idl/${proto}")
  list(APPEND generated ${out_cc})
endforeach()

add_library(socnav_idl_proto STATIC ${generated})
target_include_directories(socnav_idl_proto PUBLIC ${PROJECT_BINARY_DIR})
target_link_libraries(socnav_idl_proto PUBLIC protobuf::libprotobuf)
set_target_properties(socnav_idl_proto PROPERTIES POSITION_INDEPENDENT_CODE ON)

# --- dds idl ---
# idlc_generate makes an INTERFACE library that would compile socnav.c into every consumer:
# wrap it once. Consumers include "idl/socnav.h" (C types socnav_wire_*).
idlc_generate(TARGET socnav_idl_dds_gen FILES socnav.idl WARNINGS no-implicit-extensibility)
add_library(socnav_idl_dds STATIC)
target_link_libraries(socnav_idl_dds PRIVATE socnav_idl_dds_gen PUBLIC CycloneDDS::ddsc)
target_include_directories(socnav_idl_dds PUBLIC ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR})
set_target_properties(socnav_idl_dds PROPERTIES POSITION_INDEPENDENT_CODE ON)
# ROS 2's message types under their wire names (ros2.idl: sensor_msgs::msg::dds_::LaserScan_, ...),
# wrapped the same way; consumers include "idl/ros2.h".
idlc_generate(TARGET socnav_idl_ros2_gen FILES ros2.idl WARNINGS no-implicit-extensibility)
add_library(socnav_idl_ros2 STATIC)
target_link_libraries(socnav_idl_ros2 PRIVATE socnav_idl_ros2_gen PUBLIC CycloneDDS::ddsc)
target_include_directories(socnav_idl_ros2 PUBLIC ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR})
set_target_properties(socnav_idl_ros2 PROPERTIES POSITION_INDEPENDENT_CODE ON)
# --- end dds idl ---
