#pragma once
// Built-in aligners and refiners (internal): the registry in factory.cpp lists them by name.
#include "demoseg/registration/registration.hpp"

namespace demoseg::detail {
std::unique_ptr<InitialAligner> makeOdometryAligner(const RegistrationParams&);
std::unique_ptr<InitialAligner> makeIdentityAligner(const RegistrationParams&);
std::unique_ptr<InitialAligner> makeSacIaNarfAligner(const RegistrationParams&);
std::unique_ptr<Refiner> makeProjectiveIcp(const RegistrationParams&);
std::unique_ptr<Refiner> makePclIcp(const RegistrationParams&);
}  // namespace demoseg::detail
