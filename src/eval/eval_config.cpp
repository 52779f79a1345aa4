#include "eval/eval_config.h"
