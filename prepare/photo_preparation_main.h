// ivory_prepare's photo, highlight and light-calibration paths (issue 18, parts 2-4): their flags
// live in photo_preparation_main.cc; prepare_main.cc dispatches here when one of them is given.
#ifndef IVORY_PREPARE_PHOTO_PREPARATION_MAIN_H_
#define IVORY_PREPARE_PHOTO_PREPARATION_MAIN_H_

namespace ivory {

// True when --photos or --light_positions was given.
bool PhotoPreparationRequested();

// Runs what the flags ask; the process's exit status (0, 2 bad input, 1 cannot write).
int PhotoPreparationMain();

}  // namespace ivory

#endif  // IVORY_PREPARE_PHOTO_PREPARATION_MAIN_H_
