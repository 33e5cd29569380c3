std_msgs/Header header
actionlib_msgs/GoalStatus status
nav_msgs/GetMapResult result
