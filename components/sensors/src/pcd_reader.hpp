// PCD files read without PCL (private to palpate_sensors_core).
//
// Why not pcl::PCDReader: PCL 1.13's reader trusts the file. A header without a FIELDS line,
// or whose first line is no PCD key, is a SIGSEGV inside it; it allocates what COUNT declares
// before it reads the body (past 2 GB from 195 bytes); and it goes on parsing after the DATA
// line in ways no header check can follow — a binary body that begins with "FIELDS" or
// "COLUMNS", a binary_compressed one that begins with '#', crash it (fuzzing findings 8, 9 and
// 11 in docs/fuzzing.md). The format is small (a text header, then ascii, binary or LZF
// binary_compressed data), so palpate reads it itself, checking every count against the bytes
// that are there. For a file of PointCloud2's eight datatypes the result is what PCL's reader
// gives (the unit tests compare the two on PCL's own ascii, binary and binary_compressed
// writers); PCL's BOOL and 64-bit integer fields have no PointCloud2 datatype and are refused
// by name, as the layout check refused them before. Deliberately stricter than PCL: header
// lines that begin with blanks, the old COLUMNS for FIELDS, headers of over 1000 lines.
#pragma once

#include <palpate/sensors/cloud_files.hpp>

#include <cstddef>
#include <cstdint>
#include <string>

namespace palpate::sensors {

/// Reads `bytes`, the content of the PCD file `path` (named in every error). Throws
/// CloudFileError saying what is wrong. Fields named "_" (PCD's padding) keep their bytes in
/// the point but are not listed (PCL's reader lists them; what it converts to a point type,
/// and a PointCloud2 reader, skip them).
RecordedCloud read_pcd(const std::string& path, const std::string& bytes);

/// LZF (liblzf's format, what PCD's binary_compressed holds): decodes `in` into exactly
/// `out_size` bytes, or returns false (a reference before the start, a run past either end,
/// or fewer bytes than `out_size`).
bool lzf_decompress(const uint8_t* in, size_t in_size, uint8_t* out, size_t out_size);

}  // namespace palpate::sensors
