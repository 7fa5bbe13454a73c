; IPC 2000 blocksworld problem 4-0 (upper case, as distributed).
(DEFINE (PROBLEM BLOCKS-4-0)
(:DOMAIN BLOCKS)
(:OBJECTS D B A C )
(:INIT (CLEAR C) (CLEAR A) (CLEAR B) (CLEAR D) (ONTABLE C) (ONTABLE A)
 (ONTABLE B) (ONTABLE D) (HANDEMPTY))
(:GOAL (AND (ON D C) (ON C B) (ON B A)))
)
