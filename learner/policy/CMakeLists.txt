# lift_policy: the adapter policy over a frozen behaviour prior, acting, the
# policy checkpoint format, in-world evaluation, behaviour cloning (lift-prior).
lift_add_library(NAME lift_policy TORCH
  SOURCES src/policy.cc src/acting.cc src/serialize.cc src/evaluate.cc src/prior.cc
          src/config_check.cc
  DEPS lift::common lift::common_torch lift::proto lift::world)

lift_add_binary(NAME lift-prior TORCH
  SOURCES src/main.cc
  DEPS lift::policy)

lift_add_test(NAME lift_policy_tests TORCH
  SOURCES src/policy_test.cc src/prior_test.cc
  DEPS lift::policy
  TIMEOUT 120)
# The shared torch PCH is built -fPIC (static library); executables get
# -fPIE, which GCC refuses with that PCH. -fPIC (last wins) links fine as PIE.
foreach(t lift-prior lift_policy_tests)
  if(TARGET ${t})
    target_compile_options(${t} PRIVATE -fPIC)
  endif()
endforeach()
