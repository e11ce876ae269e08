// Boost.Asio and Boost.Beast compiled once (BOOST_*_SEPARATE_COMPILATION): the translation
// units that use them then compile ~20% faster (measured here).
#include <boost/asio/impl/src.hpp>
#include <boost/beast/src.hpp>
