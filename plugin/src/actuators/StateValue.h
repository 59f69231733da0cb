// Internal: typed access to State variables and cache entries that this library allocated
// itself, so their type is known. SimTK's Value<T>::downcast checks with a dynamic_cast, which
// the right-hand side would pay tens of times per evaluation (it showed in perf profiles).
#pragma once

#include <SimTKcommon.h>

namespace vo2sim {
namespace detail {

template <class T>
const T& valueOf(const SimTK::AbstractValue& v) {
    return static_cast<const SimTK::Value<T>&>(v).get();
}

template <class T>
T& updValueOf(SimTK::AbstractValue& v) {
    return static_cast<SimTK::Value<T>&>(v).upd();
}

}  // namespace detail
}  // namespace vo2sim
