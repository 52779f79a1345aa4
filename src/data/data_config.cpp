#include "data/data_config.h"
