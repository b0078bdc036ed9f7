# Receiver status that sensor_msgs/NavSatStatus cannot carry (RTK fixed vs. float).
uint8 QUALITY_NONE=0
uint8 QUALITY_SINGLE=1
uint8 QUALITY_DGPS=2
uint8 QUALITY_PPS=3
uint8 QUALITY_RTK_FIXED=4
uint8 QUALITY_RTK_FLOAT=5
uint8 QUALITY_DEAD_RECKONING=6
uint8 QUALITY_MANUAL=7
uint8 QUALITY_SIMULATION=8
std_msgs/Header header
uint8 quality              # GGA fix quality as received: 0 none, 1 single, 2 DGPS, 4 RTK fixed, 5 RTK float, ...
uint8 satellites
float32 hdop
float32 sigma_lat          # m, from GST; NaN when no GST has been received
float32 sigma_lon
float32 sigma_alt
