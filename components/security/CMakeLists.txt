# palpate_security: DDS-Security key material (SROS2's layout), made and checked with libcrypto;
# no DDS header (the dds layer maps an enclave onto each vendor's plugins).
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
find_package(tinyxml2 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
palpate_add_core_library(palpate_security SOURCES src/keystore.cpp
  PRIVATE_LIBS OpenSSL::Crypto tinyxml2::tinyxml2)
# `palpate security ...` (linked into the palpate program).
add_library(palpate_security_command STATIC src/security_command.cpp)
target_link_libraries(palpate_security_command PUBLIC palpate_security CLI11::CLI11
                      PRIVATE palpate_base nlohmann_json::nlohmann_json)

palpate_add_unit_test(security.unit test_security SOURCES test/test_keystore.cpp
  LIBS palpate_security OpenSSL::Crypto)
