# The layer rule, checked by the build (docs/architecture.md): a source of a layer sees only the
# public headers of its own layer and of the layers it uses, and its own private headers.
#
# 1. Every public header that no source of its layer includes first is compiled alone in its
#    layer's context (cgopt_<layer>_headers), so a header-only file cannot reach up either.
# 2. Probes: small sources built on request by CTest (layers.*). An include that points up a layer,
#    or into another layer's private headers, must fail to compile with "No such file"; an include
#    of the layer's own and lower headers must compile.

function(cgopt_headers_alone layer)
  set(sources)
  foreach(header IN LISTS ARGN)
    string(MAKE_C_IDENTIFIER ${header} id)
    set(src ${CMAKE_CURRENT_BINARY_DIR}/layer_probes/alone_${id}.cpp)
    file(CONFIGURE OUTPUT ${src} CONTENT "#include \"${header}\"\n")
    list(APPEND sources ${src})
  endforeach()
  add_library(cgopt_${layer}_headers OBJECT ${sources})
  target_link_libraries(cgopt_${layer}_headers PRIVATE cgopt_${layer})
endfunction()
cgopt_headers_alone(core cgopt/core/units.hpp cgopt/core/enum_names.hpp cgopt/core/parameter_json.hpp
                    cgopt/core/message.hpp cgopt/core/utf8.hpp cgopt/core/version.hpp)
cgopt_headers_alone(model cgopt/model/action.hpp)
cgopt_headers_alone(simulation cgopt/simulation/action_steps.hpp)
cgopt_headers_alone(control cgopt/control/controller_kind.hpp)

# name: the probe; layer: whose source it pretends to be; header: what it includes; expect:
# "compiles" or "fails".
function(cgopt_layer_probe name layer header expect)
  set(src ${CMAKE_CURRENT_BINARY_DIR}/layer_probes/${name}.cpp)
  file(CONFIGURE OUTPUT ${src} CONTENT "#include \"${header}\"\n")
  add_library(cgopt_probe_${name} OBJECT EXCLUDE_FROM_ALL ${src})
  target_link_libraries(cgopt_probe_${name} PRIVATE cgopt_${layer})
  target_include_directories(cgopt_probe_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/cpp/src/${layer})
  add_test(NAME layers.${name}
           COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --target cgopt_probe_${name})
  # One build of the tree at a time (CTest runs tests in parallel).
  set_tests_properties(layers.${name} PROPERTIES RESOURCE_LOCK cgopt_build_tree)
  if(expect STREQUAL "fails")
    set_tests_properties(layers.${name} PROPERTIES PASS_REGULAR_EXPRESSION "${header}: No such file")
  endif()
endfunction()
cgopt_layer_probe(core_cannot_include_terrain core cgopt/terrain/terrain.hpp fails)
cgopt_layer_probe(terrain_cannot_include_model terrain cgopt/model/model_params.hpp fails)
cgopt_layer_probe(model_cannot_include_simulation model cgopt/simulation/step_simulator.hpp fails)
cgopt_layer_probe(simulation_cannot_include_mdp simulation cgopt/mdp/mesh.hpp fails)
cgopt_layer_probe(mdp_cannot_include_control mdp cgopt/control/trial.hpp fails)
cgopt_layer_probe(mdp_cannot_include_job mdp cgopt/job/config.hpp fails)
cgopt_layer_probe(control_cannot_include_parallel control cgopt/parallel/process_group.hpp fails)
cgopt_layer_probe(parallel_cannot_include_control parallel cgopt/control/trial.hpp fails)
cgopt_layer_probe(mdp_cannot_include_simulation_private mdp event_location.hpp fails)
cgopt_layer_probe(mdp_sees_its_private_headers mdp chunked_build.hpp compiles)
cgopt_layer_probe(mdp_sees_lower_layers mdp cgopt/simulation/step_simulator.hpp compiles)
cgopt_layer_probe(job_sees_every_layer job cgopt/job/pipeline.hpp compiles)
