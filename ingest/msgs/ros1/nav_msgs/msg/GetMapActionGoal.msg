std_msgs/Header header
actionlib_msgs/GoalID goal_id
nav_msgs/GetMapGoal goal
