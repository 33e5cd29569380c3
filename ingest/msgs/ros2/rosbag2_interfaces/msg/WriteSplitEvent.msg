string closed_file
string opened_file
string node_name
