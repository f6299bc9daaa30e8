lift_add_library(NAME lift_image
  SOURCES src/image_io.cc
  PRIVATE_DEPS PNG::PNG GIF::GIF)

lift_add_test(NAME lift_image_tests
  SOURCES src/image_io_test.cc
  DEPS lift::image
  TIMEOUT 60)
