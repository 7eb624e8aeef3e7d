"""Unit conversions used where the report states a number in US customary units."""

#: One inch in metres (exact, by definition). The report states the transducer gain per
#: inch (report eq (2.7b)) and the valve gains in in/s/mA (report 2.4, eq (2.17)).
INCH_M = 0.0254
