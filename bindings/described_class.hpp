#pragma once
// Python classes for the described parameter structs (cgopt/parameter_fields.hpp): one property
// per field, checked against its range on assignment; a constructor taking the fields in order or
// by keyword (defaults: the C++ initializers); __repr__; to_dict(); and a docstring listing every
// field with its unit, range and default. Result structs (statistics, metrics) described the same
// way get read-only properties and as_dict() (def_described_result). Nothing here names a field.

#include <string>
#include <type_traits>
#include <vector>

#include <pybind11/pybind11.h>

#include "cgopt/core/parameter_fields.hpp"

#include "numpy_arrays.hpp"

namespace cgopt::python {

namespace py = pybind11;

/// A field's value as Python sees it: enumerations by name (a str, equal to the member of cgopt's
/// enum of that name: python/cgopt/vocabulary.py), numbers and strings as themselves.
template <class T>
py::object field_to_python(const T& value) {
  if constexpr (std::is_enum_v<T>)
    return py::str(enum_name(value));
  else
    return py::cast(value);
}

/// A Python value for a field, converted and checked; raises TypeError or ValueError naming it.
template <class T>
T field_from_python(const py::handle& h, const Field& f, const std::string& owner) {
  T value{};
  try {
    if constexpr (std::is_enum_v<T>) {  // a name: a str, or a member of cgopt's str enums
      if (!py::isinstance<py::str>(h))
        throw py::type_error(owner + "." + f.name + ": takes a name (" + enum_names_joined<T>(", ") +
                             "), got " + std::string(py::str(py::type::of(h))));
      const std::string name = h.cast<std::string>();
      value = enum_from_name<T>(name);
      if (const std::string note = enum_deprecation<T>(name); !note.empty())
        if (PyErr_WarnEx(PyExc_DeprecationWarning, (owner + "." + f.name + ": " + note).c_str(), 1) != 0)
          throw py::error_already_set();
    } else if constexpr (std::is_integral_v<T> && !std::is_same_v<T, bool>)
      value = h.cast<T>();
    else
      value = h.cast<T>();
    check_field(value, f);
  } catch (const py::cast_error&) {
    throw py::type_error(owner + "." + f.name + ": cannot take " + std::string(py::str(py::type::of(h))));
  } catch (const std::invalid_argument& e) {
    throw py::value_error(owner + "." + f.name + ": " + e.what());
  }
  return value;
}

template <class T>
std::vector<std::string> field_names() {
  std::vector<std::string> names;
  T::describe_fields([&](auto, const Field& f) { names.emplace_back(f.name); });
  return names;
}

/// Sets p's fields from positional values (in description order) and keywords. An unknown
/// keyword raises TypeError("unknown <what> 'x' (allowed: ...)").
template <class T>
void set_fields(T& p, const py::args& args, const py::kwargs& kwargs, const std::string& owner,
                const std::string& what) {
  const std::vector<std::string> names = field_names<T>();
  if (args.size() > names.size())
    throw py::type_error(owner + " takes at most " + std::to_string(names.size()) +
                         " positional values, got " + std::to_string(args.size()));
  for (const auto& item : kwargs) {
    const std::string name = py::str(item.first);
    if (std::find(names.begin(), names.end(), name) == names.end()) {
      std::string allowed;
      for (const std::string& n : names) allowed += (allowed.empty() ? "" : ", ") + n;
      throw py::type_error("unknown " + what + " '" + name + "' (allowed: " + allowed + ")");
    }
  }
  std::size_t i = 0;
  T::describe_fields([&](auto get, const Field& f) {
    using V = field_type_t<T, decltype(get)>;
    const bool positional = i++ < args.size();
    const bool keyword = kwargs.contains(f.name);
    if (positional && keyword) throw py::type_error(owner + ": " + f.name + " given twice");
    if (positional) std::invoke(get, p) = field_from_python<V>(args[i - 1], f, owner);
    if (keyword) std::invoke(get, p) = field_from_python<V>(kwargs[f.name], f, owner);
  });
}

template <class T, class = void>
struct has_validate : std::false_type {};
template <class T>
struct has_validate<T, std::void_t<decltype(std::declval<const T&>().validate())>> : std::true_type {};

/// "<summary>\n\nFields (also keyword arguments):\n  m: mass of each leg [kg] (> 0); default 2\n..."
template <class T>
std::string described_doc(const std::string& summary) {
  std::string doc = summary + "\n\nFields (keyword arguments, or positional in this order):";
  const T defaults{};
  T::describe_fields([&](auto get, const Field& f) {
    using V = field_type_t<T, decltype(get)>;
    const V& value = std::invoke(get, const_cast<T&>(defaults));
    doc += "\n  " + std::string(f.name) + ": " + field_summary<V>(f, false) + "; default " +
           std::string(py::repr(field_to_python(value)));
  });
  return doc;
}

/// Adds the constructor, one property per field, __repr__ and to_dict() to a class of T.
template <class T, class... Options>
py::class_<T, Options...>& def_described(py::class_<T, Options...>& cls) {
  const std::string owner = py::str(cls.attr("__name__"));
  cls.def(py::init([owner](const py::args& args, const py::kwargs& kwargs) {
    T p{};
    set_fields(p, args, kwargs, owner, owner + " parameter");
    if constexpr (has_validate<T>::value) {
      try {
        p.validate();
      } catch (const std::invalid_argument& e) {
        throw py::value_error(e.what());
      }
    }
    return p;
  }));
  T::describe_fields([&](auto get, const Field& f) {
    using V = field_type_t<T, decltype(get)>;
    cls.def_property(
        f.name, [get](const T& p) { return field_to_python(std::invoke(get, const_cast<T&>(p))); },
        [get, f, owner](T& p, const py::object& v) {
          std::invoke(get, p) = field_from_python<V>(v, f, owner);
        },
        field_summary<V>(f, false).c_str());
  });
  cls.def(
      "to_dict",
      [](const T& p) {
        py::dict d;
        for_each_field(p, [&](const auto& value, const Field& f) { d[f.name] = field_to_python(value); });
        return d;
      },
      "Every field by name.");
  cls.def("__repr__", [owner](const T& p) {
    std::string s;
    for_each_field(p, [&](const auto& value, const Field& f) {
      s +=
          (s.empty() ? "" : ", ") + std::string(f.name) + "=" + std::string(py::repr(field_to_python(value)));
    });
    return owner + "(" + s + ")";
  });
  return cls;
}

/// Whether T has a field description (describe_fields).
struct IgnoreFields {
  template <class Get>
  void operator()(Get, const Field&) const {}
};
template <class T, class = void>
struct is_described : std::false_type {};
template <class T>
struct is_described<T, std::void_t<decltype(T::describe_fields(IgnoreFields{}))>> : std::true_type {};

template <class T>
struct is_vector : std::false_type {};
template <class T>
struct is_vector<std::vector<T>> : std::true_type {};

template <class T>
py::dict result_dict(const T& r);

/// A result field as Python sees it: vectors as NumPy arrays, a nested result as its object (or,
/// in as_dict, its dict), the rest as parameter fields are.
template <class V>
py::object result_value(const V& v, bool nested_as_dict) {
  if constexpr (is_described<V>::value)
    return nested_as_dict ? py::object(result_dict(v)) : py::cast(v);
  else if constexpr (is_vector<V>::value)
    return to_numpy(v);
  else
    return field_to_python(v);
}

template <class T>
py::dict result_dict(const T& r) {
  py::dict d;
  for_each_field(r, [&](const auto& value, const Field& f) { d[f.name] = result_value(value, true); });
  return d;
}

/// Adds one read-only property per described field (its help and unit as the docstring) and
/// as_dict() to a class of a result struct T.
template <class T, class... Options>
py::class_<T, Options...>& def_described_result(py::class_<T, Options...>& cls) {
  T::describe_fields([&](auto get, const Field& f) {
    const std::string doc = std::string(f.help) + (*f.unit ? " [" + std::string(f.unit) + "]" : "");
    cls.def_property_readonly(
        f.name, [get](const T& r) { return result_value(std::invoke(get, const_cast<T&>(r)), false); },
        doc.c_str());
  });
  cls.def("as_dict", &result_dict<T>,
          "Every field by name; arrays as NumPy arrays, nested results as dicts.");
  return cls;
}

}  // namespace cgopt::python
