#include "sim/drives.hpp"
#include "ui/main_window.hpp"
