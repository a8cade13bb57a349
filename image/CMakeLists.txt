# SPDX-License-Identifier: Apache-2.0
# image: the model-image container (see docs/model-image.md): header, section
# table, CRC32C, SHA-256 and Ed25519 (libsodium), read-only mmap, A/B slots.
# Schema-agnostic: tracker/model says what the sections mean.
pirouette_component(NAME image
  SOURCES src/crc32c.cpp src/crypto.cpp src/verify.cpp src/builder.cpp src/mapping.cpp src/slots.cpp
  PUBLIC_LIBS common
  PRIVATE_LIBS PkgConfig::SODIUM)
if(PIROUETTE_FUZZ AND CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  # Coverage for libFuzzer (tests/image/fuzz_model_loader.cpp).
  target_compile_options(image PRIVATE -fsanitize=fuzzer-no-link)
endif()
