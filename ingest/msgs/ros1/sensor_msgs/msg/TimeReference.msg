std_msgs/Header header
time time_ref
string source
