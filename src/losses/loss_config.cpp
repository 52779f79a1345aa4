#include "losses/loss_config.h"
