# Scheduling only (read by ctest after the GoogleTest cases are discovered,
# see TEST_INCLUDE_FILES in CMakeLists.txt): ctest -j starts the highest COST
# first when it has no measured times (a clean build: no
# Testing/Temporary/CTestCostData.txt), and the rest in the order of their
# numbers. These are the longest GoogleTest cases numbered late (medium_test
# and photon_test come after integrator_test): given a cost they start early
# and overlap the many short ones, instead of running on one core at the end
# while the other waits. (The long integrator_test cases are numbered early
# already; parameterised names carry gtest's "  # GetParam() = ..." and are
# left out.) A name that no longer exists is ignored, not an error: keep the
# list in step with the tests when renaming one.
set_tests_properties(
  MediumIntegrators.VpmShrinkingBeamBiasFallsBelowHalfAPercent
  PROPERTIES COST 900)
set_tests_properties(
  MediumIntegrators.VpmFurnaceWithinItsBiasBound
  PROPERTIES COST 800)
set_tests_properties(
  Convergence.VpmErrorSlopeMatchesTheory
  Convergence.VcmThroughSphereErrorSlopeMatchesTheory
  MediumIntegrators.VpmAgreesWithPtOnCloud
  Agreement.LongPpmAgreesWithBdpt
  PROPERTIES COST 700)
