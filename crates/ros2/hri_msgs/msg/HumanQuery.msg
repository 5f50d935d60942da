# A question to a person (topic human/query).
uint64 id              # chosen by the asker; the answer carries it back
string text            # the question
string subject         # what it is about, for a program to judge ("room 3", "open door 4")
string[] choices       # the possible answers ("yes", "no")
float64 timeout_s      # seconds to wait before taking no answer
