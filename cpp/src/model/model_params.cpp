#include "cgopt/model/model_params.hpp"

namespace cgopt {

ModelParams ModelParams::goswami() {
  ModelParams p;
  p.m = 5.0;
  p.mh = 10.0;
  return p;
}

}  // namespace cgopt
