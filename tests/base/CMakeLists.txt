cellar_test(base_test
  SOURCES check_test.cc mix_test.cc
  DEPS cellar_base)
