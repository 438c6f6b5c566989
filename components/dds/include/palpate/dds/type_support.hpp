// Type support: the one serializer both DDS backends use.
//
// A TypeSupport is a table of plain functions over `void*` samples, made once per IDL type
// by `type_support<T>()` from the fastddsgen (Fast CDR) code of T. The Fast DDS backend
// wraps it in a TopicDataType, the Cyclone backend in a ddsi_sertype/ddsi_serdata pair, so
// both put the same XCDR1 bytes on the wire and neither has per-type code.
//
// Wire format (what ROS 2 expects): a 4-byte encapsulation header `00 01 00 00` (CDR_LE)
// followed by plain CDR of the struct, no padding after the last member.
#pragma once

#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>
#include <fastcdr/exceptions/Exception.h>

#include <algorithm>
#include <cstddef>
#include <cstring>
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <new>
#include <string>

namespace palpate::dds {

/// DDS and ROS names of an IDL type; specialised by the generated palpate/msgs.hpp.
template <class T>
struct TypeNames;

/// Size of the encapsulation header that starts every serialized sample.
inline constexpr size_t kEncapsulationSize = 4;

struct TypeSupport {
  const char* dds_name;  ///< e.g. "sensor_msgs::msg::dds_::JointState_"
  const char* ros_name;  ///< e.g. "sensor_msgs/msg/JointState"
  size_t sample_size;    ///< sizeof(T)
  size_t sample_align;   ///< alignof(T)
  /// Upper bound fastddsgen computes (sequences of 100, strings of 255): a pool hint only.
  size_t max_serialized_size_hint;
  void (*construct)(void* where);
  void (*destruct)(void* sample);
  /// Serialized size of `sample` including the encapsulation header.
  size_t (*serialized_size)(const void* sample);
  /// Writes header + CDR into buf[0, capacity); false if it does not fit.
  bool (*serialize)(const void* sample, uint8_t* buf, size_t capacity, size_t* length);
  /// Reads header + CDR (either endianness); false on a malformed or truncated buffer,
  /// leaving `sample` valid but unspecified.
  bool (*deserialize)(const uint8_t* buf, size_t length, void* sample);
  bool (*equal)(const void* a, const void* b);
};

namespace detail {

template <class T>
size_t serialized_size(const void* sample) {
  return kEncapsulationSize + T::getCdrSerializedSize(*static_cast<const T*>(sample), 0);
}

template <class T>
bool serialize(const void* sample, uint8_t* buf, size_t capacity, size_t* length) {
  // Fast CDR skips alignment padding without writing it: zero it, so the bytes on the wire
  // are deterministic and carry no stale memory.
  std::memset(buf, 0, std::min(capacity, serialized_size<T>(sample)));
  eprosima::fastcdr::FastBuffer buffer(reinterpret_cast<char*>(buf), capacity);
  eprosima::fastcdr::Cdr cdr(buffer, eprosima::fastcdr::Cdr::LITTLE_ENDIANNESS,
                             eprosima::fastcdr::Cdr::DDS_CDR);
  try {
    cdr.serialize_encapsulation();
    static_cast<const T*>(sample)->serialize(cdr);
  } catch (const eprosima::fastcdr::exception::Exception&) {
    return false;
  }
  *length = cdr.getSerializedDataLength();
  return true;
}

template <class T>
bool deserialize(const uint8_t* buf, size_t length, void* sample) {
  if (length < kEncapsulationSize) return false;
  // Only plain CDR (XCDR1) in either byte order: 00 00 (BE) or 00 01 (LE).
  if (buf[0] != 0 || buf[1] > 1) return false;
  eprosima::fastcdr::FastBuffer buffer(const_cast<char*>(reinterpret_cast<const char*>(buf)),
                                       length);
  eprosima::fastcdr::Cdr cdr(buffer, eprosima::fastcdr::Cdr::DEFAULT_ENDIAN,
                             eprosima::fastcdr::Cdr::DDS_CDR);
  try {
    cdr.read_encapsulation();
    static_cast<T*>(sample)->deserialize(cdr);
    // A CDR string holds no NUL (IDL: "any character except NUL"). Fast CDR keeps one that
    // arrives inside a string and serializes the string only up to it, so such a sample would
    // change when sent on (found by fuzzing): refused like any malformed sample.
    if (!TypeNames<T>::strings_without_nul(*static_cast<const T*>(sample))) return false;
  } catch (const eprosima::fastcdr::exception::Exception&) {
    return false;
  } catch (const std::bad_alloc&) {
    return false;
  } catch (const std::length_error&) {
    return false;
  }
  return true;
}

}  // namespace detail

/// The type support of an IDL type T (a fastddsgen class with TypeNames<T>).
template <class T>
const TypeSupport& type_support() {
  static const TypeSupport support{
      TypeNames<T>::dds,
      TypeNames<T>::ros,
      sizeof(T),
      alignof(T),
      kEncapsulationSize + T::getMaxCdrSerializedSize(0),
      [](void* where) { new (where) T(); },
      [](void* sample) { static_cast<T*>(sample)->~T(); },
      &detail::serialized_size<T>,
      &detail::serialize<T>,
      &detail::deserialize<T>,
      [](const void* a, const void* b) {
        return *static_cast<const T*>(a) == *static_cast<const T*>(b);
      },
  };
  return support;
}

/// What the generated registry knows of each type, for tools that pick a type by name.
struct TypeEntry {
  const TypeSupport* support;
  void (*print_yaml)(std::ostream& out, const void* sample);
  void (*fill_sample)(void* sample, uint32_t seed);
};

template <class T>
TypeEntry make_type_entry(void (*print)(std::ostream&, const void*),
                          void (*fill)(void*, uint32_t)) {
  return TypeEntry{&type_support<T>(), print, fill};
}

/// A heap sample of a type known only at run time (CLI, tests).
class DynamicSample {
 public:
  explicit DynamicSample(const TypeSupport& ts)
      : ts_(&ts), storage_(::operator new(ts.sample_size, std::align_val_t(ts.sample_align))) {
    ts_->construct(storage_);
  }
  ~DynamicSample() {
    ts_->destruct(storage_);
    ::operator delete(storage_, std::align_val_t(ts_->sample_align));
  }
  DynamicSample(const DynamicSample&) = delete;
  DynamicSample& operator=(const DynamicSample&) = delete;
  void* get() { return storage_; }
  const void* get() const { return storage_; }
  const TypeSupport& support() const { return *ts_; }

 private:
  const TypeSupport* ts_;
  void* storage_;
};

}  // namespace palpate::dds
