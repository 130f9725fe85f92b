// A model's declarative parameter spec (common/param_binder.hpp): the binder, under the
// models namespace where the packages name it.
#pragma once

#include "common/param_binder.hpp"

namespace hopstab::models {
using hopstab::ParamSpecBinder;
}  // namespace hopstab::models
