// Internal: the two vendor backends behind palpate::dds::Participant.
#pragma once

#include <palpate/dds/participant.hpp>

namespace palpate::dds::detail {

std::shared_ptr<Participant> make_fastdds_participant(const ParticipantOptions& options);
std::shared_ptr<Participant> make_cyclone_participant(const ParticipantOptions& options);

/// The configuration string palpate gives Cyclone's dds_create_domain for `options`, or "" if
/// Cyclone should configure the domain itself (from CYCLONEDDS_URI: unsecured, network
/// transport). A configuration string replaces CYCLONEDDS_URI, so on the network transport the
/// user's `env_uri` (its file URIs and XML fragments) comes first and the <Security> element
/// after it: the operator's interfaces and peers stay, and the domain is secured. On loopback
/// CYCLONEDDS_URI is left out: its interfaces must not add the machine's real one.
std::string cyclone_domain_config(const ParticipantOptions& options, const char* env_uri);

/// The property every secured palpate participant announces (propagated in SPDP, which stays
/// clear), its value the authentication plugin's class id: Cyclone's built-in participant topic
/// shows no identity token, so an unsecured Cyclone participant learns it is refused from this.
inline constexpr const char* kSecurityProperty = "palpate.security";
inline constexpr const char* kAuthClassId = "DDS:Auth:PKI-DH:1.0";

/// The USER_DATA a secured Cyclone participant announces itself with ("palpate.security=<auth>;",
/// in ROS 2's "key=value;" form: rmw writes "enclave=...;" there), and the authentication read
/// back from any participant's USER_DATA ("" if it holds no such key).
std::string security_user_data();
std::string auth_from_user_data(const std::string& user_data);

/// What an unsecured participant says, once, on discovering a secured one: the secured side
/// drops it without a word (governance: allow_unauthenticated_participants false).
std::string unsecured_peer_warning(const std::string& peer_name, int domain_id, const std::string& auth);

/// Vendor name from the two first bytes of a GUID prefix.
std::string vendor_name(uint8_t b0, uint8_t b1);
std::string guid_hex(const uint8_t* bytes16);

}  // namespace palpate::dds::detail
