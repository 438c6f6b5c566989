#!/usr/bin/python3
"""Generate palpate's generic type registry from the IDL files.

Reads the IDL subset palpate uses (nested modules, @final structs, members that are
primitives, strings, other structs, fixed arrays and unbounded sequences) and writes one
C++ header + source that, for every struct:
  * names its DDS type (`<pkg>::msg::dds_::<Name>_`) and ROS type (`<pkg>/msg/<Name>`),
  * prints a sample as YAML (for `palpate topic echo`),
  * fills a sample with non-trivial content from a seed (for the interop tests),
  * fills a sample from YAML, by field name as `ros2 topic pub` takes it (for
    `palpate topic pub`): fields left out keep their defaults, an unknown field, a value of
    the wrong kind or out of its type's range, or a fixed array of the wrong length is an
    error naming the field's path (`header.stamp.sec`, `position[2]`),
  * registers it by DDS type name with its serializer (palpate::dds::type_support<T>),
  * gives its ROS 2 message definition (`ros2msg`, as rosbag2's MCAP storage and the Foxglove
    WebSocket protocol carry it): the type's fields in .msg syntax, then each type it uses
    once, depth first, after a line of 80 '=' and a line `MSG: pkg/Type`. Fields only (IDL
    constants are not part of a message's layout).
Serialization itself is fastddsgen's Fast CDR code; nothing here touches the wire.

usage: idl_codegen.py OUT_DIR IDL_ROOT FILE.idl...
"""
import os
import re
import sys

# IDL primitive → (C++ type, ROS 2 .msg type).
PRIMITIVE_TYPES = {
    "boolean": ("bool", "bool"), "octet": ("uint8_t", "byte"), "char": ("char", "char"),
    "int8": ("int8_t", "int8"), "uint8": ("uint8_t", "uint8"), "int16": ("int16_t", "int16"),
    "uint16": ("uint16_t", "uint16"), "int32": ("int32_t", "int32"), "uint32": ("uint32_t", "uint32"),
    "int64": ("int64_t", "int64"), "uint64": ("uint64_t", "uint64"),
    "short": ("int16_t", "int16"), "unsigned short": ("uint16_t", "uint16"), "long": ("int32_t", "int32"),
    "unsigned long": ("uint32_t", "uint32"), "long long": ("int64_t", "int64"),
    "unsigned long long": ("uint64_t", "uint64"),
    "float": ("float", "float32"), "double": ("double", "float64"), "string": ("std::string", "string"),
}
PRIMITIVES = {idl: cpp for idl, (cpp, _) in PRIMITIVE_TYPES.items()}
MSG_PRIMITIVES = {idl: msg for idl, (_, msg) in PRIMITIVE_TYPES.items()}


class IdlError(Exception):
    pass


def strip_comments(text):
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    return re.sub(r"//[^\n]*", "", text)


def parse(path):
    """Return a list of (scoped_name, [(kind, type, name, array_len)]) for the structs in path."""
    text = strip_comments(open(path, encoding="utf-8").read())
    text = re.sub(r"^\s*#[^\n]*", "", text, flags=re.M)
    tokens = re.findall(r"[A-Za-z_][A-Za-z0-9_]*(?:::[A-Za-z_][A-Za-z0-9_]*)*|@[A-Za-z_]+(?:\([^)]*\))?|[{};<>\[\]=,]|[^\s]", text)
    structs = []
    scope = []
    stack = []  # what each '{' opened: ('module', name) or ('struct', name) or ('other',)
    i = 0
    current = None
    while i < len(tokens):
        t = tokens[i]
        if t.startswith("@"):
            i += 1
            continue
        if t == "module":
            scope.append(tokens[i + 1])
            if tokens[i + 2] != "{":
                raise IdlError(f"{path}: expected '{{' after module {tokens[i+1]}")
            stack.append(("module",))
            i += 3
            continue
        if t == "struct":
            name = tokens[i + 1]
            if tokens[i + 2] != "{":
                raise IdlError(f"{path}: forward declarations are not supported ({name})")
            current = ("::".join(scope + [name]), [])
            stack.append(("struct",))
            i += 3
            continue
        if t == "const":
            while tokens[i] != ";":
                i += 1
            i += 1
            continue
        if t == "}":
            kind = stack.pop()
            if kind[0] == "module":
                scope.pop()
            elif kind[0] == "struct":
                structs.append(current)
                current = None
            i += 1
            if i < len(tokens) and tokens[i] == ";":
                i += 1
            continue
        if current is not None:
            # member: [sequence<T>|T] name [ '[' N ']' ] ;
            j = i
            if t == "sequence":
                if tokens[j + 1] != "<":
                    raise IdlError(f"{path}: bad sequence in {current[0]}")
                elem = tokens[j + 2]
                if tokens[j + 3] != ">":
                    raise IdlError(f"{path}: bounded or nested sequences are not supported in {current[0]}")
                kind, typ, j = "seq", elem, j + 4
            else:
                words = []
                while tokens[j] in ("unsigned", "long", "short") or not words:
                    words.append(tokens[j])
                    j += 1
                    if words[-1] not in ("unsigned", "long", "short"):
                        break
                kind, typ = "one", " ".join(words)
            name = tokens[j]
            if name.startswith("_"):
                name = name[1:]  # IDL escaped identifier
            j += 1
            arr = None
            if tokens[j] == "[":
                arr = int(tokens[j + 1])
                if arr <= 0 or tokens[j + 2] != "]":
                    raise IdlError(f"{path}: bad array length in {current[0]}.{name}")
                j += 3
                kind = "arr"
            if tokens[j] != ";":
                raise IdlError(f"{path}: expected ';' after {current[0]}.{name}, got {tokens[j]!r}")
            current[1].append((kind, typ, name, arr))
            i = j + 1
            continue
        raise IdlError(f"{path}: unexpected token {t!r}")
    if stack:
        raise IdlError(f"{path}: unbalanced braces")
    return structs


def msg_type_name(scoped):
    """pkg::msg::dds_::Name_ → pkg/Name (how .msg fields and MSG: lines name a type)."""
    parts = scoped.split("::")
    if len(parts) != 4 or parts[1] != "msg" or parts[2] != "dds_" or not parts[3].endswith("_"):
        raise IdlError(f"{scoped}: not in the ROS 2 layout <pkg>::msg::dds_::<Name>_")
    return f"{parts[0]}/{parts[3][:-1]}"


def ros2msg_schema(name, by_name):
    """The ros2msg text of struct `name`: its fields, then every dependency once, depth first."""
    def fields(n):
        lines = []
        for kind, typ, mname, arr in by_name[n]:
            t = MSG_PRIMITIVES[typ] if typ in MSG_PRIMITIVES else msg_type_name(typ)
            if kind == "seq":
                t += "[]"
            elif kind == "arr":
                t += f"[{arr}]"
            lines.append(f"{t} {mname}")
        return "\n".join(lines)

    order = []

    def visit(n):
        for _, typ, _, _ in by_name[n]:
            if typ not in PRIMITIVES and typ not in order:
                order.append(typ)
                visit(typ)

    visit(name)
    text = fields(name)
    for dep in order:
        text += "\n" + "=" * 80 + "\nMSG: " + msg_type_name(dep) + "\n" + fields(dep)
    return text


def cpp_type(typ, scope):
    if typ in PRIMITIVES:
        return PRIMITIVES[typ]
    return "::" + typ


def main():
    out_dir, idl_root, files = sys.argv[1], sys.argv[2], sys.argv[3:]
    structs = []
    headers = []
    for f in files:
        rel = os.path.relpath(f, idl_root)
        headers.append(rel[:-4] + ".h")
        structs.extend(parse(f))
    known = {name for name, _ in structs}
    for name, members in structs:
        for kind, typ, mname, _ in members:
            if typ not in PRIMITIVES and typ not in known:
                raise IdlError(f"{name}.{mname}: unknown type {typ}")

    h = []
    h.append("// Generated by tools/idl_codegen.py from idl/. Do not edit.")
    h.append("#pragma once")
    h.append("#include <palpate/dds/type_support.hpp>")
    h.append("#include <ostream>")
    for inc in headers:
        h.append(f'#include "{inc}"')
    h.append("namespace palpate::dds {")
    for name, _ in structs:
        ros = name.replace("::msg::dds_::", "/msg/")[:-1]
        h.append(f'template <> struct TypeNames<::{name}> {{')
        h.append(f'  static constexpr const char* dds = "{name}";')
        h.append(f'  static constexpr const char* ros = "{ros}";')
        h.append(f"  /// False if a string in the sample holds a NUL (type_support's deserialize refuses it).")
        h.append(f"  static bool strings_without_nul(const ::{name}& sample);")
        h.append("};")
    h.append("}  // namespace palpate::dds")
    h.append("namespace palpate::msgs {")
    for name, _ in structs:
        h.append(f"void print_yaml(std::ostream& out, const ::{name}& sample, int indent = 0);")
        h.append(f"void fill_sample(::{name}& sample, uint32_t seed);")
    h.append("/// Fills `sample` (a default-constructed sample of the type named `dds_or_ros_name`) from YAML")
    h.append("/// text, fields by name (`{buttons: [1]}`); throws std::invalid_argument naming the field's")
    h.append("/// path and what is wrong with it, or the type if it is not one of palpate's.")
    h.append("void sample_from_yaml(const std::string& dds_or_ros_name, const std::string& yaml_text, void* sample);")
    h.append("/// Every IDL struct, by DDS type name: used by the CLI and the interop tests.")
    h.append("const std::vector<palpate::dds::TypeEntry>& all_types();")
    h.append("const palpate::dds::TypeEntry* find_type(const std::string& dds_or_ros_name);")
    h.append("/// The ROS 2 message definition (encoding ros2msg) of a type, by DDS or ROS name")
    h.append("/// (`sensor_msgs/msg/JointState`); nullptr if the type is not one of palpate's IDL types.")
    h.append("const char* ros2msg_schema(const std::string& dds_or_ros_name);")
    h.append("}  // namespace palpate::msgs")

    c = []
    c.append("// Generated by tools/idl_codegen.py from idl/. Do not edit.")
    c.append('#include "palpate/msgs.hpp"')
    c.append("#include <yaml-cpp/yaml.h>")
    c.append("#include <cfloat>\n#include <cstdint>\n#include <limits>\n#include <stdexcept>\n#include <string>\n#include <type_traits>")
    c.append("namespace palpate::msgs {")
    c.append("namespace {")
    c.append("void pad(std::ostream& out, int indent) { for (int i = 0; i < indent; ++i) out << ' '; }")
    c.append("void print_value(std::ostream& out, bool v) { out << (v ? \"true\" : \"false\"); }")
    c.append("void print_value(std::ostream& out, uint8_t v) { out << static_cast<unsigned>(v); }")
    c.append("void print_value(std::ostream& out, int8_t v) { out << static_cast<int>(v); }")
    c.append("void print_value(std::ostream& out, char v) { out << static_cast<int>(v); }")
    c.append("template <class N> void print_value(std::ostream& out, N v) { out << v; }")
    c.append("void print_value(std::ostream& out, const std::string& v) {")
    c.append("  out << '\"';")
    c.append("  for (char ch : v) { if (ch == '\"' || ch == '\\\\') out << '\\\\'; out << ch; }")
    c.append("  out << '\"';")
    c.append("}")
    c.append("// Values that exercise the encoding: extremes, signed zero, denormals, multi-byte text.")
    c.append("template <class N> N make_number(uint32_t k) {")
    c.append("  using L = std::numeric_limits<N>;")
    c.append("  switch (k % 5) {")
    c.append("    case 0: return L::max();")
    c.append("    case 1: return L::lowest();")
    c.append("    case 2: return L::is_integer ? N(0) : N(-0.0);")
    c.append("    case 3: return L::is_integer ? N(k & 0x7f) : L::denorm_min();")
    c.append("    default: return L::is_integer ? N(1) : N(3.141592653589793);")
    c.append("  }")
    c.append("}")
    c.append("template <> bool make_number<bool>(uint32_t k) { return k % 2 == 1; }")
    c.append("std::string make_string(uint32_t k) {")
    c.append("  static const char* words[] = {\"MTMR\", \"outer_yaw\", \"PSM1_base\", \"z\\u00e9ro \\u00b5m\", \"a longer string that does not fit in SSO\"};")
    c.append("  return std::string(words[k % 5]) + \"#\" + std::to_string(k);")
    c.append("}")
    c.append("[[noreturn]] void bad(const std::string& path, const std::string& what) {")
    c.append("  throw std::invalid_argument((path.empty() ? std::string(\"the sample\") : path) + \": \" + what);")
    c.append("}")
    c.append("std::string shown(const YAML::Node& v) { return v.IsScalar() ? \"'\" + v.Scalar() + \"'\" : std::string(v.IsSequence() ? \"a list\" : \"a mapping\"); }")
    c.append("void read_value(const YAML::Node& v, bool& out, const std::string& path) {")
    c.append("  if (!v.IsScalar() || !YAML::convert<bool>::decode(v, out)) bad(path, shown(v) + \" is not true or false\");")
    c.append("}")
    c.append("void read_value(const YAML::Node& v, std::string& out, const std::string& path) {")
    c.append("  if (!v.IsScalar()) bad(path, shown(v) + \" is not a string\");")
    c.append("  out = v.Scalar();")
    c.append("}")
    c.append("// Numbers: through the widest type of their kind, then checked against the field's range")
    c.append("// (yaml-cpp would read a uint8 as a character, and wrap out-of-range integers).")
    c.append("template <class N> void read_value(const YAML::Node& v, N& out, const std::string& path) {")
    c.append("  if constexpr (std::is_floating_point_v<N>) {")
    c.append("    double d;")
    c.append("    if (!v.IsScalar() || !YAML::convert<double>::decode(v, d)) bad(path, shown(v) + \" is not a number\");")
    c.append("    out = static_cast<N>(d);")
    c.append("  } else if constexpr (std::is_signed_v<N>) {")
    c.append("    long long i;")
    c.append("    if (!v.IsScalar() || !YAML::convert<long long>::decode(v, i)) bad(path, shown(v) + \" is not an integer\");")
    c.append("    if (i < std::numeric_limits<N>::min() || i > std::numeric_limits<N>::max())")
    c.append("      bad(path, shown(v) + \" is out of range [\" + std::to_string(std::numeric_limits<N>::min()) + \", \" + std::to_string(std::numeric_limits<N>::max()) + \"]\");")
    c.append("    out = static_cast<N>(i);")
    c.append("  } else {")
    c.append("    unsigned long long u;")
    c.append("    if (!v.IsScalar() || v.Scalar().find('-') != std::string::npos || !YAML::convert<unsigned long long>::decode(v, u))")
    c.append("      bad(path, shown(v) + \" is not an unsigned integer\");")
    c.append("    if (u > std::numeric_limits<N>::max()) bad(path, shown(v) + \" is above \" + std::to_string(std::numeric_limits<N>::max()));")
    c.append("    out = static_cast<N>(u);")
    c.append("  }")
    c.append("}")
    c.append("}  // namespace")
    for name, _ in structs:
        c.append(f"void from_yaml(const YAML::Node& node, ::{name}& sample, const std::string& path);")

    def member_from_yaml(kind, typ, mname, arr):
        prim = typ in PRIMITIVES
        acc = f"sample.{mname}()"
        lines = [f'    if (key == "{mname}") {{']
        if kind == "one":
            lines.append(f"      {'read_value' if prim else 'from_yaml'}(kv.second, {acc}, at);")
        else:
            lines.append("      const YAML::Node& list = kv.second;")
            lines.append("      if (!list.IsSequence()) bad(at, shown(list) + \" is not a list\");")
            if kind == "arr":
                lines.append(f"      if (list.size() != {arr}) bad(at, std::to_string(list.size()) + \" values, the field holds {arr}\");")
            else:
                lines.append(f"      {acc}.resize(list.size());")
            lines.append("      for (size_t i = 0; i < list.size(); ++i) {")
            lines.append("        const std::string at_i = at + \"[\" + std::to_string(i) + \"]\";")
            if prim:
                ct = PRIMITIVES[typ]
                # through a local: std::vector<bool> has no bool& to read into
                lines.append(f"        {ct} v{{}};")
                lines.append("        read_value(list[i], v, at_i);")
                lines.append(f"        {acc}[i] = v;")
            else:
                lines.append(f"        from_yaml(list[i], {acc}[i], at_i);")
            lines.append("      }")
        lines.append("      continue;")
        lines.append("    }")
        return lines

    def member_print(kind, typ, mname, arr):
        lines = []
        prim = typ in PRIMITIVES
        acc = f"sample.{mname}()"
        if kind == "one":
            if prim:
                lines.append(f'  pad(out, indent); out << "{mname}: "; print_value(out, {acc}); out << "\\n";')
            else:
                lines.append(f'  pad(out, indent); out << "{mname}:\\n"; print_yaml(out, {acc}, indent + 2);')
        else:
            if prim:
                lines.append(f'  pad(out, indent); out << "{mname}: [";')
                lines.append(f"  {{ bool first = true; for (const auto& v : {acc}) {{ if (!first) out << \", \"; first = false; print_value(out, v); }} }}")
                lines.append('  out << "]\\n";')
            else:
                lines.append(f'  pad(out, indent); out << "{mname}:" << ({acc}.empty() ? " []\\n" : "\\n");')
                lines.append(f'  for (const auto& v : {acc}) {{ pad(out, indent); out << "-\\n"; print_yaml(out, v, indent + 2); }}')
        return lines

    def member_fill(kind, typ, mname, arr, idx):
        lines = []
        prim = typ in PRIMITIVES
        acc = f"sample.{mname}()"
        seedexpr = f"seed * 31u + {idx}u"
        if prim:
            ct = PRIMITIVES[typ]
            gen = "make_string(k)" if typ == "string" else f"make_number<{ct}>(k)"
        if kind == "one":
            if prim:
                lines.append(f"  {{ uint32_t k = {seedexpr}; {acc} = {gen}; }}")
            else:
                lines.append(f"  fill_sample({acc}, {seedexpr});")
        elif kind == "arr":
            lines.append(f"  for (size_t i = 0; i < {acc}.size(); ++i) {{ uint32_t k = {seedexpr} + uint32_t(i);")
            lines.append(f"    {acc}[i] = {gen if prim else 'decltype(' + acc + '[i]){}'}; }}")
        else:
            lines.append(f"  {acc}.resize(1 + ({seedexpr}) % 4);")
            lines.append(f"  for (size_t i = 0; i < {acc}.size(); ++i) {{ uint32_t k = {seedexpr} + uint32_t(i);")
            if prim:
                lines.append(f"    {acc}[i] = {gen}; }}")
            else:
                lines.append(f"    fill_sample({acc}[i], k); }}")
        return lines

    for name, members in structs:
        ros = name.replace("::msg::dds_::", "/msg/")[:-1]
        c.append(f"void from_yaml(const YAML::Node& node, ::{name}& sample, const std::string& path) {{")
        c.append("  if (node.IsNull()) return;")
        c.append(f'  if (!node.IsMap()) bad(path, shown(node) + " is not a mapping of {ros}\'s fields");')
        c.append("  for (const auto& kv : node) {")
        c.append("    const std::string key = kv.first.Scalar();")
        c.append('    const std::string at = path.empty() ? key : path + "." + key;')
        if not members:
            c.append("    (void)sample;")
        for m in members:
            c.extend(member_from_yaml(*m))
        c.append(f'    bad(at, "{ros} has no such field");')
        c.append("  }")
        c.append("}")
        c.append(f"void print_yaml(std::ostream& out, const ::{name}& sample, int indent) {{")
        if not members:
            c.append("  (void)out; (void)sample; (void)indent;")
        for m in members:
            c.extend(member_print(*m))
        c.append("}")
        c.append(f"void fill_sample(::{name}& sample, uint32_t seed) {{")
        if not members:
            c.append("  (void)sample; (void)seed;")
        for idx, m in enumerate(members):
            c.extend(member_fill(*m, idx))
        c.append("}")

    c.append("}  // namespace palpate::msgs")
    c.append("namespace palpate::dds {")
    for name, members in structs:
        c.append(f"bool TypeNames<::{name}>::strings_without_nul(const ::{name}& sample) {{")
        checks = []
        for kind, typ, mname, _ in members:
            if typ == "string":
                test = "{v}.find('\\0') != std::string::npos"
            elif typ in PRIMITIVES:
                continue
            else:
                test = f"!TypeNames<::{typ}>::strings_without_nul({{v}})"
            if kind == "one":
                checks.append(f"  if ({test.format(v=f'sample.{mname}()')}) return false;")
            else:
                checks.append(f"  for (const auto& v : sample.{mname}()) if ({test.format(v='v')}) return false;")
        c.extend(checks if checks else ["  (void)sample;"])
        c.append("  return true;")
        c.append("}")
    c.append("}  // namespace palpate::dds")
    c.append("namespace palpate::msgs {")
    c.append("const std::vector<palpate::dds::TypeEntry>& all_types() {")
    c.append("  static const std::vector<palpate::dds::TypeEntry> types = {")
    for name, _ in structs:
        c.append(f"    palpate::dds::make_type_entry<::{name}>(")
        c.append(f"        [](std::ostream& o, const void* s) {{ print_yaml(o, *static_cast<const ::{name}*>(s), 0); }},")
        c.append(f"        [](void* s, uint32_t seed) {{ fill_sample(*static_cast<::{name}*>(s), seed); }}),")
    c.append("  };")
    c.append("  return types;")
    c.append("}")
    c.append("void sample_from_yaml(const std::string& type, const std::string& text, void* sample) {")
    c.append("  YAML::Node node;")
    c.append("  try {")
    c.append("    node = YAML::Load(text);")
    c.append("  } catch (const YAML::Exception& e) {")
    c.append("    throw std::invalid_argument(std::string(\"not YAML: \") + e.what());")
    c.append("  }")
    for name, _ in structs:
        ros = name.replace("::msg::dds_::", "/msg/")[:-1]
        c.append(f'  if (type == "{name}" || type == "{ros}") return from_yaml(node, *static_cast<::{name}*>(sample), "");')
    c.append('  throw std::invalid_argument("type " + type + " is not one of palpate\'s IDL types");')
    c.append("}")
    c.append("const palpate::dds::TypeEntry* find_type(const std::string& name) {")
    c.append("  for (const auto& t : all_types()) {")
    c.append("    if (name == t.support->dds_name || name == t.support->ros_name) return &t;")
    c.append("  }")
    c.append("  return nullptr;")
    c.append("}")
    by_name = dict(structs)
    c.append("const char* ros2msg_schema(const std::string& name) {")
    for name, _ in structs:
        ros = name.replace("::msg::dds_::", "/msg/")[:-1]
        text = ros2msg_schema(name, by_name)
        if ")palpate_msg\"" in text:
            raise IdlError(f"{name}: definition text holds the raw-string delimiter")
        c.append(f'  if (name == "{name}" || name == "{ros}")')
        c.append(f'    return R"palpate_msg({text})palpate_msg";')
    c.append("  return nullptr;")
    c.append("}")
    c.append("}  // namespace palpate::msgs")

    os.makedirs(os.path.join(out_dir, "palpate"), exist_ok=True)
    for path, lines in ((os.path.join(out_dir, "palpate", "msgs.hpp"), h),
                        (os.path.join(out_dir, "palpate_msgs_registry.cpp"), c)):
        tmp = path + ".tmp"
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write("\n".join(lines) + "\n")
        os.replace(tmp, path)


if __name__ == "__main__":
    try:
        main()
    except (IdlError, OSError, IndexError, ValueError) as e:
        print(f"idl_codegen: error: {e}", file=sys.stderr)
        sys.exit(1)
