# A person's answer (topic human/answer).
uint64 id              # the question's id
int32 choice           # index into the question's choices; -1: no answer in time, or in words
string text            # an answer in words ("what is this?"); empty for a choice
