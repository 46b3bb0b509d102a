#pragma once
#include <Eigen/Core>
#include "core/base/error.hpp"
#include "core/store/map_store.hpp"
