/* The one header bindgen reads: Ipopt's C interface (Debian's coinor-libipopt-dev, 3.11). */
#include <IpStdCInterface.h>
