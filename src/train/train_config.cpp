#include "train/train_config.h"
